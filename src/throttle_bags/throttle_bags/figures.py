"""PNG figures of a run in the paper's style: speed against reference, error, throttle, surfaces.

One figure per run, from a :class:`throttle_core.simulator.Run` (a bag through
:func:`throttle_bags.reader.aligned`, or the offline simulator): speed and
reference [rpm], tracking error [rpm], throttle [deg], the two surfaces, and
the estimates when adaptation runs.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from throttle_core.units import rad_s_to_rpm, rad_to_deg  # noqa: E402


def plot_run(run, scenario, path, title: str | None = None) -> Path:
    """Write the run's figure to ``path`` (PNG) and return the path."""
    t = run.t
    adaptive = (
        scenario.params["adaptation"]["ct.law"] != "off"
        or scenario.params["adaptation"]["max.law"] != "off"
    )
    rows = 5 if adaptive else 4
    fig, axes = plt.subplots(rows, 1, figsize=(8.0, 2.0 * rows + 0.6), sharex=True)
    speed, ref = rad_s_to_rpm(run.speed), rad_s_to_rpm(run.speed_des)
    axes[0].plot(t, ref, "k--", lw=1.0, label="desired")
    axes[0].plot(t, speed, "C0", lw=1.0, label="engine speed")
    axes[0].set_ylabel("speed [rpm]")
    axes[0].legend(loc="upper right", fontsize=8)
    axes[1].plot(t, speed - ref, "C3", lw=0.8)
    for bound in (20.0, -20.0):
        axes[1].axhline(bound, color="0.6", lw=0.6, ls=":")
    axes[1].set_ylabel("error [rpm]")
    axes[2].plot(
        t,
        rad_to_deg(run.signal("throttle/command", "plate_rad")),
        "C2",
        lw=0.8,
        label="stepper command",
    )
    state = "pi_controller/state" if scenario.controller == "pi" else "manifold_surface/state"
    axes[2].plot(
        t, rad_to_deg(run.signal(state, "plate_des_rad")), "C1", lw=0.6, alpha=0.7, label="desired"
    )
    axes[2].set_ylabel("throttle [deg]")
    axes[2].legend(loc="upper right", fontsize=8)
    if scenario.controller == "pi":
        axes[3].plot(t, rad_s_to_rpm(run.signal(state, "error_rad_s")), "C0", lw=0.8)
        axes[3].set_ylabel("PI error [rpm]")
    else:
        axes[3].plot(t, rad_s_to_rpm(run.signal("speed_surface/state", "s1_rad_s")), "C0", lw=0.8)
        axes[3].set_ylabel("S1 [rpm]")
        s2 = run.signal("manifold_surface/state", "s2_kg")
        if np.isfinite(s2).any():
            twin = axes[3].twinx()
            twin.plot(t, s2 * 1e3, "C4", lw=0.6, alpha=0.7)
            twin.set_ylabel("S2 [g]", color="C4")
    if adaptive:
        plant = scenario.params["engine_plant"]
        axes[4].plot(
            t,
            run.signal("adaptation/estimates", "ct_hat") / plant["plant.ct"],
            "C0",
            lw=1.0,
            label="Ct_hat / Ct",
        )
        axes[4].plot(
            t,
            run.signal("adaptation/estimates", "max_hat_kg_s") / plant["plant.max_kg_s"],
            "C1",
            lw=1.0,
            label="MAX_hat / MAX",
        )
        axes[4].axhline(1.0, color="k", lw=0.6, ls="--")
        axes[4].set_ylabel("estimate / truth")
        axes[4].legend(loc="lower right", fontsize=8)
    axes[-1].set_xlabel("time [s]")
    analysis = scenario.params["analysis"]
    heading = title or analysis["title"] or scenario.name
    if analysis["figure"]:
        heading = f"Fig. {analysis['figure']} -- {heading}"
    fig.suptitle(heading, fontsize=10)
    for ax in axes:
        ax.grid(True, lw=0.3)
    fig.tight_layout()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
