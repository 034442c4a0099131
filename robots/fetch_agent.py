"""The hierarchical active-inference agent for the simulated Fetch: models.agent's agent given the
Fetch's arm chain and base geometry (from the URDF table; no scene is compiled)."""
from __future__ import annotations

from models.agent.agent import ActiveInferenceAgent
from models.agent.hierarchy import AgentConfig
from models.agent.perception import perception_for
from robots.haif import fetch_chain, fetch_geometry


def make_agent(retry: bool = True, replan: bool = True, map: str = "privileged", **controller) -> ActiveInferenceAgent:
    """The `aif` agent of `aif episode` / `aif bench` (aif-noretry: retry=False; aif-noreplan:
    replan=False; map: "privileged", "vbgs" or "vbgs-nav", models.agent.perception.MAP_CHOICES).
    controller: models.haif.whole_body.declare_whole_body's parameters."""
    perception = perception_for(map)
    if perception is not None:            # the map's obstacle schedule, unless the caller sets its own
        controller = {**perception.controller_params(), **controller}
    return ActiveInferenceAgent(fetch_chain(), fetch_geometry(), AgentConfig(retry=retry, replan=replan),
                                perception=perception, **controller)
