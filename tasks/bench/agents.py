"""The agent table of `aif bench` / `aif episode`: names (and `module:factory`) to agent factories.

A factory is called with no arguments, once per episode, and returns an agent: `reset(obs, info)`,
`step(obs) -> (10,) action`, optionally `skill_records()`, `config()`, `env_options()` (keyword
options of the environment it needs, e.g. cameras), `attach(env)` (privileged agents only: the
oracle), `close()`. Entries are resolved lazily, so naming `oracle` never imports the agent of
`models`, and a missing module or optional extra is a clear `AgentSpecError`. A map choice other
than the default `privileged` (`--map vbgs`) goes to factories that take a `map` keyword (the aif
agents); any other agent refuses it.
"""
from __future__ import annotations

import functools
import importlib
import inspect
from dataclasses import dataclass, field
from typing import Callable

#: an optional dependency (module name) -> the pip install that brings it
EXTRAS = {"mink": 'pip install -e ".[bench]"  (or pip install mink)',
          "ray": 'pip install -e ".[bench]"  (or pip install ray)'}


#: the map choices of `--map` (models.agent.perception.MAP_CHOICES; named here so that parsing the
#: command line imports no model)
MAPS = ("privileged", "vbgs", "vbgs-nav")
DEFAULT_MAP = "privileged"


class AgentSpecError(ValueError):
    """An agent name or `module:factory` that does not resolve to a factory."""


@dataclass(frozen=True)
class AgentEntry:
    """module:function, called with `options` as keyword arguments."""

    module: str
    function: str
    options: dict = field(default_factory=dict)
    description: str = ""


AGENTS: dict[str, AgentEntry] = {
    "aif": AgentEntry("robots.fetch_agent", "make_agent", {}, "the hierarchical active-inference agent"),
    "aif-noretry": AgentEntry("robots.fetch_agent", "make_agent", {"retry": False}, "aif, retry model off"),
    "aif-noreplan": AgentEntry("robots.fetch_agent", "make_agent", {"replan": False}, "aif, task level does not re-plan"),
    "baseline": AgentEntry("tasks.baseline", "make_baseline", {}, "sense-plan-act with mink inverse kinematics"),
    "oracle": AgentEntry("tasks.bench.oracle_agent", "make_oracle", {}, "privileged scripted oracle (teleports)"),
    "oracle-physical": AgentEntry("tasks.bench.oracle_agent", "make_oracle", {"physical": True},
                                  "oracle pulling handles instead of setting joints"),
}


def missing_extra_hint(error: ModuleNotFoundError) -> str:
    """'; <pip install ...>' when the missing module is an optional extra, else ''."""
    top = (error.name or "").split(".")[0]
    return f"; install it with {EXTRAS[top]}" if top in EXTRAS else ""


def _import(module: str, function: str, what: str) -> Callable:
    try:
        loaded = importlib.import_module(module)
    except ModuleNotFoundError as error:
        raise AgentSpecError(f"agent {what!r} needs {module}.{function}, but module {error.name!r} cannot be "
                             f"imported{missing_extra_hint(error) or ' (not built yet?)'}") from error
    factory = getattr(loaded, function, None)
    if not callable(factory):
        raise AgentSpecError(f"agent {what!r} needs {module}.{function}, which {module} does not define")
    return factory


def _factory(spec: str) -> Callable[..., object]:
    if spec in AGENTS:
        entry = AGENTS[spec]
        return functools.partial(_import(entry.module, entry.function, spec), **entry.options)
    if ":" in spec:
        module, _, function = spec.partition(":")
        if module and function:
            return _import(module, function, spec)
    raise AgentSpecError(f"unknown agent {spec!r} (one of {', '.join(AGENTS)}, or module:factory)")


def resolve(spec: str, map: str = DEFAULT_MAP) -> Callable[[], object]:
    """The factory of `spec` (a name of AGENTS or `module:factory`) with map choice `map`;
    raises AgentSpecError (an unknown map, or a map other than the default for an agent without one)."""
    if map not in MAPS:
        raise AgentSpecError(f"unknown map {map!r} (choose from {', '.join(MAPS)})")
    factory = _factory(spec)
    if map == DEFAULT_MAP:
        return factory
    if "map" not in inspect.signature(factory).parameters:
        raise AgentSpecError(f"agent {spec!r} has no map level, so it cannot use --map {map} "
                             f"(the aif agents can; use --map {DEFAULT_MAP} for {spec!r})")
    return functools.partial(factory, map=map)


def parse_agents(text: str, map: str = DEFAULT_MAP) -> tuple[str, ...]:
    """A comma list of agent specs, each checked to resolve with map choice `map`; duplicates refused."""
    specs = tuple(part.strip() for part in text.split(",") if part.strip())
    if not specs:
        raise AgentSpecError("no agent given (e.g. --agent aif,baseline)")
    if len(set(specs)) != len(specs):
        raise AgentSpecError(f"an agent is named twice in {text!r}")
    for spec in specs:
        resolve(spec, map)
    return specs


resolve_agent = resolve          # the name tasks.commands.episode imports
