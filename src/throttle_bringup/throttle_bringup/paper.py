"""Regenerate the paper's fourteen figures from runs of the graph, with a report.

``python -m throttle_bringup.paper [--out results/paper] [--scenarios NAME ...] [--offline]``

Each scenario of :data:`PAPER` runs through the node graph in lock-step
(``--offline``: through the offline simulator, written as a bag with the
graph's topics), is read back from its bag, and gives its figure(s) and
metrics; the PI baseline runs the same scenario offline.  ``report.md``
sets the paper's claim beside the measured numbers and, for a full run, a
claim-by-claim verdict (:func:`claims`: offline over five seeds, twenty for
the sines, the paper's laws and the robust additions on the test-stand
engine).  A progress bar
shows the scenarios as they run.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from tqdm import tqdm  # noqa: E402

from throttle_bags.analysis import run_metrics  # noqa: E402
from throttle_bags.figures import plot_run  # noqa: E402
from throttle_bags.offline_bag import write_offline_bag  # noqa: E402
from throttle_bags.reader import aligned, read_bag  # noqa: E402
from throttle_core.config import config_dir, load_scenario  # noqa: E402
from throttle_core.metrics import tracking_error  # noqa: E402
from throttle_core.report import markdown_table  # noqa: E402
from throttle_core.simulator import simulate  # noqa: E402

from .run import GraphRunner, fresh_folder  # noqa: E402

#: scenario -> (figures it gives, the paper's claim)
PAPER = {
    "fig01_sim_sine_1hz": ("1", "no delay, no model error: very good tracking of a 1 Hz sine"),
    "fig02_sim_step": ("2", "no delay, no model error: very good tracking of a step"),
    "fig03_sim_delay_no_advance": ("3", "70 ms delay, plain law: phase shift and overshoot"),
    "fig04_sim_delay_advance": ("4", "70 ms delay, time-advanced law: lag and overshoot removed"),
    "fig05_06_sim_adapt_original": ("5, 6", "original adaptation of C_t and MAX works"),
    "fig07_08_sim_adapt_modified": (
        "7, 8",
        "modified adaptation works, smoother than the original",
    ),
    "fig09_experiment_1hz": ("9", "experiment: 1 Hz tracked within 20 rpm"),
    "fig10_experiment_2hz": ("10", "experiment: 2 Hz tracked within 20 rpm"),
    "fig11_experiment_3hz": ("11", "experiment: 3 Hz tracked within 20 rpm"),
    "fig12_experiment_step": ("12", "experiment: step tracked"),
    "fig12_experiment_sharp_step": ("12 (sharp)", "(not in the paper) the step without a blend"),
    "fig13_14_experiment_adapt_original": (
        "13, 14",
        "experiment, 50 % errors: original laws stable",
    ),
    "fig13_14_experiment_adapt_modified": (
        "13, 14",
        "experiment, 50 % errors: modified laws better, especially C_t",
    ),
}


def _estimate_figure(runs: dict, key: str, truth_key: str, label: str, title: str, path: Path):
    """One estimate of several runs against its truth (Figs. 13, 14)."""
    fig, ax = plt.subplots(figsize=(8.0, 3.2))
    for name, (run, scenario) in runs.items():
        law = scenario.params["adaptation"]["ct.law"]
        truth = scenario.params["engine_plant"][truth_key]
        ax.plot(run.t, run.signal("adaptation/estimates", key) / truth, lw=1.0, label=f"{law} law")
    ax.axhline(1.0, color="k", lw=0.6, ls="--", label="truth")
    ax.set_xlabel("time [s]")
    ax.set_ylabel(f"{label} / truth")
    ax.set_title(title, fontsize=10)
    ax.grid(True, lw=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def run_scenario(name: str, folder: Path, offline: bool, env=None):
    """Run ``name`` (graph or offline), return (the run read from its bag, scenario)."""
    scenario = load_scenario(name)
    bag = folder / name / "bag"
    if offline:
        write_offline_bag(simulate(scenario), bag)
    else:
        result = GraphRunner(name, out=fresh_folder(folder / name), env=env).run(timeout_s=600)
        if not result.ok:
            raise RuntimeError(f"{name}: " + "; ".join(result.failures))
    return aligned(read_bag(bag), scenario), scenario


def generate(
    out: Path, names=None, offline: bool = False, env=None, with_claims: bool = False
) -> dict:
    """Run the scenarios, write the figures, metrics.json and report.md into ``out``."""
    out.mkdir(parents=True, exist_ok=True)
    names = list(names or PAPER)
    rows, runs = [], {}
    for name in tqdm(names, desc="paper figures", unit="scenario", file=sys.stdout):
        run, scenario = run_scenario(name, out / "runs", offline, env)
        runs[name] = (run, scenario)
        metrics = run_metrics(run, scenario)
        figures, claim = PAPER.get(name, ("", ""))
        if not name.startswith("fig13_14"):
            stem = (
                "fig" + "_".join(f.strip().zfill(2) for f in figures.split(","))
                if figures
                else name
            )
            metrics["figure"] = str(plot_run(run, scenario, out / f"{stem}.png"))
        pi = simulate(scenario, controller="pi")
        pi_err = tracking_error(pi.t, pi.speed, pi.speed_des, scenario.settle_time)
        metrics["pi"] = {k: float(v) for k, v in pi_err.items()}
        rows.append({"scenario": name, "figures": figures, "claim": claim, "metrics": metrics})
    adaptive = {
        n: runs[n]
        for n in ("fig13_14_experiment_adapt_original", "fig13_14_experiment_adapt_modified")
        if n in runs
    }
    if adaptive:
        _estimate_figure(
            adaptive,
            "ct_hat",
            "plant.ct",
            "Ct_hat",
            "Fig. 13 -- parameter adaptation, Ct_hat, experiment",
            out / "fig13.png",
        )
        _estimate_figure(
            adaptive,
            "max_hat_kg_s",
            "plant.max_kg_s",
            "MAX_hat",
            "Fig. 14 -- parameter adaptation, MAX_hat, experiment",
            out / "fig14.png",
        )
    (out / "metrics.json").write_text(json.dumps(rows, indent=2, default=float) + "\n")
    text = report(rows, "offline simulator" if offline else "node graph")
    if with_claims:
        verdicts = claims()
        (out / "claims.json").write_text(json.dumps(verdicts, indent=2) + "\n")
        text += "\n## Claim by claim\n\n" + claims_markdown(verdicts)
    (out / "report.md").write_text(text)
    return {"rows": rows, "out": out}


ROBUST = config_dir() / "modes" / "robust.yaml"
LIMIT_RPM = 20.0


def _errors(name, seeds, robust=False, controller=None, settle=None):
    """Per-seed RMS and peak [rpm] (offline, one engine per run) and the runs' estimates."""
    out = []
    for seed in seeds:
        files = [ROBUST] if robust else []
        over = {"engine_plant": {"seed": seed}}
        sc = load_scenario(name, *files, overrides=over)
        run = simulate(sc, controller=controller)
        err = tracking_error(run.t, run.speed, run.speed_des, settle or sc.settle_time)
        out.append((float(err["rms_rpm"]), float(err["peak_rpm"]), run))
    return out


def _span(values) -> str:
    return f"{min(values):.1f}-{max(values):.1f}" if len(values) > 1 else f"{values[0]:.1f}"


def claims(seeds=(1, 2, 3, 4, 5), sine_seeds=tuple(range(1, 21))) -> list[dict]:
    """The paper's claims, one by one, measured (offline, one engine per run, ``seeds``; the
    20 rpm claims of Figs 9-11 on ``sine_seeds``, the issue's 20)."""
    rows = []

    def verdict(ok):
        return "reproduced" if ok else "NOT reproduced"

    one = _errors("fig01_sim_sine_1hz", seeds[:1])[0]
    step = _errors("fig02_sim_step", seeds[:1])[0]
    rows.append(
        {
            "claim": "Figs 1-2 (simulation, no delay, no model error): very good tracking",
            "measured": f"1 Hz sine RMS {one[0]:.2f} rpm; step peak {step[1]:.2f} rpm",
            "verdict": verdict(one[0] < 1.0 and step[1] < 5.0),
        }
    )
    plain = _errors("fig03_sim_delay_no_advance", seeds[:1])[0]
    adv = _errors("fig04_sim_delay_advance", seeds[:1])[0]
    rows.append(
        {
            "claim": "Figs 3-4: with the 70 ms delay the plain law lags and overshoots; the "
            "time advance removes it",
            "measured": f"RMS {plain[0]:.2f} rpm without advance, {adv[0]:.2f} with eq (22)",
            "verdict": verdict(plain[0] > 10.0 * adv[0]),
        }
    )
    for name, label in (
        ("fig05_06_sim_adapt_original", "original"),
        ("fig07_08_sim_adapt_modified", "modified"),
    ):
        run = _errors(name, seeds[:1])[0][2]
        sc = load_scenario(name)
        ct = (
            run.signal("adaptation/estimates", "ct_hat")[-1] / sc.params["engine_plant"]["plant.ct"]
        )
        mx = (
            run.signal("adaptation/estimates", "max_hat_kg_s")[-1]
            / sc.params["engine_plant"]["plant.max_kg_s"]
        )
        rows.append(
            {
                "claim": f"Figs {'5-6' if label == 'original' else '7-8'} (simulation): the "
                f"{label} laws adapt C_t and MAX",
                "measured": f"final C_t_hat/C_t {ct:.3f}, MAX_hat/MAX {mx:.3f}",
                "verdict": verdict(abs(ct - 1.0) < 0.03 and abs(mx - 1.0) < 0.03),
            }
        )
    for name, hz in (
        ("fig09_experiment_1hz", 1),
        ("fig10_experiment_2hz", 2),
        ("fig11_experiment_3hz", 3),
    ):
        for robust in (False, True):
            got = _errors(name, sine_seeds, robust)
            peaks, rms = [g[1] for g in got], [g[0] for g in got]
            mode = "robust additions" if robust else "the paper's laws"
            over = sum(p >= LIMIT_RPM for p in peaks)
            rows.append(
                {
                    "claim": f"Fig. {8 + hz} (test stand, {mode}): {hz} Hz within 20 rpm",
                    "measured": f"peak {_span(peaks)} rpm ({over} of {len(peaks)} seeds at 20 "
                    f"or more), RMS {_span(rms)} rpm",
                    "verdict": verdict(max(peaks) < LIMIT_RPM),
                }
            )
    smooth = _errors("fig12_experiment_step", seeds[:1], settle=2.5)[0]
    sharp = _errors("fig12_experiment_sharp_step", seeds[:1], settle=2.5)[0]
    rows.append(
        {
            "claim": "Fig. 12 (test stand): the step is tracked",
            "measured": f"peak error 0.7 s after the step's end: {smooth[1]:.1f} rpm (0.3 s "
            f"blend), {sharp[1]:.1f} rpm (sharp step, through the reference guard)",
            "verdict": verdict(smooth[1] < LIMIT_RPM and sharp[1] < LIMIT_RPM),
        }
    )
    laws = {}
    for law in ("original", "modified"):
        got = _errors(f"fig13_14_experiment_adapt_{law}", seeds)
        ct = [
            np.std(g[2].signal("adaptation/estimates", "ct_hat")[g[2].t >= 5.0]) / 1.5 for g in got
        ]
        laws[law] = (np.median([g[0] for g in got]), np.median(ct))
    better = laws["modified"][0] < laws["original"][0] and laws["modified"][1] < laws["original"][1]
    rows.append(
        {
            "claim": "Figs 13-14 (test stand, C_t and MAX +50 %): the modified laws are better, "
            "especially for C_t",
            "measured": f"median RMS {laws['modified'][0]:.2f} (modified) against "
            f"{laws['original'][0]:.2f} rpm (original); C_t_hat spread after 5 s "
            f"{100 * laws['modified'][1]:.2f} % against {100 * laws['original'][1]:.2f} %",
            "verdict": verdict(better),
        }
    )
    return rows


def claims_markdown(rows) -> str:
    """The claims table."""
    heads = ["the paper says", "measured here", "verdict"]
    return markdown_table(heads, [[r["claim"], r["measured"], r["verdict"]] for r in rows]) + "\n"


def report(rows, source: str) -> str:
    """The report's markdown: the paper's claim beside the measured numbers."""
    lines = [
        f"# The paper's figures, reproduced ({source}, lock-step, seed 1)",
        "",
        "Tracking error of the true speed against the reference after each scenario's "
        "settling time; the PI baseline runs the same scenario (offline).",
        "",
    ]
    heads = ["fig.", "scenario", "paper", "RMS [rpm]", "peak [rpm]", "PI RMS [rpm]"]
    heads += ["C_t est. / truth", "MAX est. / truth"]
    cells = []
    for row in rows:
        m = row["metrics"]
        ct = m.get("ct_hat", {}).get("final_ratio", float("nan"))
        mx = m.get("max_hat", {}).get("final_ratio", float("nan"))
        cells.append(
            [row["figures"], f"`{row['scenario']}`", row["claim"]]
            + [f"{m['tracking']['rms_rpm']:.2f}", f"{m['tracking']['peak_rpm']:.2f}"]
            + [f"{m['pi']['rms_rpm']:.1f}", f"{ct:.3f}", f"{mx:.3f}"]
        )
    return "\n".join(lines + [markdown_table(heads, cells)]) + "\n"


def main(argv=None) -> int:
    """Command line: the paper's figures and report."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("results") / "paper")
    parser.add_argument("--scenarios", nargs="*")
    parser.add_argument(
        "--offline", action="store_true", help="offline simulator instead of the graph"
    )
    args = parser.parse_args(argv)
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    result = generate(args.out, args.scenarios, args.offline, with_claims=not args.scenarios)
    print((result["out"] / "report.md").read_text())
    print(f"figures and report in {result['out']}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
