"""The VBGS perception map (DESIGN.md section 6) as models: camera frames to world points, the
`map` level declaration, the obstacle query over the map's ellipsoids and its floor grid."""
from models.vbgs.camera import CameraFrame, PinholeIntrinsics
from models.vbgs.candidates import TreeNearestComponents
from models.vbgs.declaration import CameraPort, MapHandles, declare_map
from models.vbgs.ellipsoids import EllipsoidObstacles
from models.vbgs.floor import floor_grid

__all__ = ["CameraFrame", "CameraPort", "EllipsoidObstacles", "MapHandles", "PinholeIntrinsics", "declare_map",
           "TreeNearestComponents", "floor_grid"]
