"""examples/vbgs_fit.py on generated npz streams: the JSON line, and its scores against
scikit-learn's GaussianMixture.score_samples holding the map's plug-in parameters."""
from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
import pytest
from scipy.linalg import block_diag
from sklearn.mixture import GaussianMixture
from sklearn.mixture._gaussian_mixture import _compute_precision_cholesky

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "examples"))
import vbgs_fit  # noqa: E402


def _stream(rng, frames=5, per_frame=400):
    centres = np.array([[0.0, 0.0, 0.5], [1.0, 0.5, 0.2], [0.3, 1.2, 0.9]])
    colours = np.array([[0.8, 0.2, 0.2], [0.2, 0.8, 0.2], [0.2, 0.2, 0.8]])
    which = rng.integers(0, 3, size=frames * per_frame)
    xyz = centres[which] + rng.normal(scale=[0.15, 0.1, 0.05], size=(len(which), 3))
    rgb = np.clip(colours[which] + rng.normal(scale=0.05, size=(len(which), 3)), 0, 1)
    return np.hstack([xyz, rgb]), np.repeat(np.arange(frames), per_frame)


def _sklearn_scores(fitted, test):
    """score_samples of sklearn GaussianMixtures holding our plug-in parameters (3-D and 6-D)."""
    scores = []
    for colour in (False, True):
        means = np.hstack([fitted.means, fitted.colour_means]) if colour else fitted.means
        covariances = (np.array([block_diag(c, fitted.colour_variance * np.eye(3)) for c in fitted.covariances])
                       if colour else fitted.covariances)
        g = GaussianMixture(len(fitted.weights), covariance_type="full")
        g.weights_, g.means_, g.covariances_ = fitted.weights, means, covariances
        g.precisions_cholesky_ = _compute_precision_cholesky(covariances, "full")
        scores.append(g.score_samples(test if colour else test[:, :3]).mean())
    return scores


def test_vbgs_fit_json_line_and_scores(tmp_path, capsys):
    rng = np.random.default_rng(0)
    train, frame = _stream(rng)
    shuffled = rng.permutation(len(train))                      # rows out of frame order
    np.savez(tmp_path / "train.npz", points=train[shuffled], frame=frame[shuffled])
    test, test_frame = _stream(rng, frames=1)
    np.savez(tmp_path / "test.npz", points=test, frame=test_frame)
    vbgs_fit.main(["--train", str(tmp_path / "train.npz"), "--test", str(tmp_path / "test.npz"),
                   "--components", "12", "--json"])
    result = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert set(result) == {"components", "frames", "train_points", "test_loglik_xyz", "test_loglik", "ms_per_frame"}
    assert (result["components"], result["frames"], result["train_points"]) == (12, 5, 2000)
    points, order = vbgs_fit.load_stream(str(tmp_path / "train.npz"))
    mixture, _, _ = vbgs_fit.fit_online(points, order, 12, vbgs_fit.MixturePrior(covariance=np.eye(3) * 0.01))
    xyz, six = _sklearn_scores(mixture.plug_in(), test)
    assert result["test_loglik_xyz"] == pytest.approx(xyz, rel=1e-9)
    assert result["test_loglik"] == pytest.approx(six, rel=1e-9)
    assert result["ms_per_frame"] > 0


def test_vbgs_fit_names_what_a_stream_lacks(tmp_path):
    np.savez(tmp_path / "bad.npz", points=np.zeros((3, 6)))
    with pytest.raises(vbgs_fit.StreamError, match="lacks \\['frame'\\]"):
        vbgs_fit.load_stream(str(tmp_path / "bad.npz"))
