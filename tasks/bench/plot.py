"""stages.png: stage-wise completion per task, one panel per task, one bar per agent and stage,
with the 95 % intervals as error bars (the layout of the seed paper's results figure)."""
from __future__ import annotations

from pathlib import Path


def plot_stages(summary: dict, out: Path) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    tasks_ = summary["tasks"]
    if not tasks_:
        return out
    widths = [len(next(iter(agents.values()))["stages"]) + 1 for agents in tasks_.values()]
    figure, axes = plt.subplots(1, len(tasks_), figsize=(1.0 + 0.6 * sum(widths), 4.4), squeeze=False,
                                gridspec_kw={"width_ratios": widths})
    agent_names = list(dict.fromkeys(agent for agents in tasks_.values() for agent in agents))
    colours = {agent: plt.get_cmap("tab10")(k % 10) for k, agent in enumerate(agent_names)}
    for axis, (task, agents) in zip(axes[0], tasks_.items()):
        stages = list(next(iter(agents.values()))["stages"]) + ["success"]
        width = 0.8 / len(agents)
        for k, (agent, cell) in enumerate(agents.items()):
            rates = [cell["stages"].get(s, 0.0) for s in stages[:-1]] + [cell["success"]]
            intervals = [cell["stages_ci"].get(s, [0.0, 0.0]) for s in stages[:-1]] + [cell["success_ci"]]
            low = [max(0.0, r - i[0]) for r, i in zip(rates, intervals)]      # >= 0 despite rounding at 0 and 1
            high = [max(0.0, i[1] - r) for r, i in zip(rates, intervals)]
            x = np.arange(len(stages)) + (k - (len(agents) - 1) / 2) * width
            axis.bar(x, rates, width, color=colours[agent], label=agent,
                     yerr=[low, high], capsize=2, error_kw={"linewidth": 0.8})
        axis.set_xticks(np.arange(len(stages)), stages, rotation=45, ha="right", fontsize=8)
        axis.set_ylim(0.0, 1.05)
        counts = sorted({cell["episodes"] for cell in agents.values()})
        axis.set_title(f"{task} (n = {', '.join(map(str, counts))} per agent)", fontsize=10)
        axis.grid(axis="y", alpha=0.3)
    axes[0][0].set_ylabel("stage completion (fraction)")
    handles = {h.get_label(): h for axis in axes[0] for h in axis.containers if not h.get_label().startswith("_")}
    figure.legend(list(handles.values()), list(handles), loc="upper right", ncol=len(handles), fontsize=8)
    figure.suptitle("Stage-wise completion (95 % intervals)", fontsize=10, x=0.02, ha="left")
    figure.tight_layout(rect=(0, 0, 1, 0.92))
    out = Path(out)
    figure.savefig(out, dpi=120)
    plt.close(figure)
    return out
