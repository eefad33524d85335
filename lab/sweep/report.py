"""The sweep report directory: ``report.md``, ``dashboard.png`` and the worst runs' scenarios.

- ``report.md``: one table row per family × navigator — runs, success rate with its 95 %
  Wilson interval, collisions at fault and not, timeouts, give-ups, errors, the median minimum
  clearance (m) and the median ratio of path length to the shortest way over successful runs —
  then per navigator over all families the same with the at-fault contacts split into
  static obstacles and walls, and movers (each with its share of the runs), then per navigator
  the same outcomes by the room the layout leaves the body (``SPARE_BINS_M``: the case's
  ``spare_m``, the clearance of the widest way less the footprint's half-width), then the
  worst runs, each with the `ugv sim` command that reproduces it.
- ``dashboard.png``: success rate per family with its interval (one bar per navigator), the
  histogram of minimum clearances, the success rate by room to spare (with its interval, one
  line per navigator), and thumbnails of the ``WORST_SHOWN`` worst runs: layout at
  t = 0 (movers outlined), the shortest way (dashed), the driven path and the first contact.
- ``cases/NAME.toml``: the scenario of each worst run.
"""

from __future__ import annotations

import math
from bisect import bisect_right
from collections.abc import Mapping
from pathlib import Path

from lab.sweep.cases import Case, write_case
from lab.sweep.stats import Tally, by_navigator, groups, tally, worst

WORST_SHOWN = 12
SPARE_BINS_M = (0.0, 0.05, 0.10, 0.15, 0.20, 0.30, 0.50)
"""Lower edges (m) of the bins of room to spare in the report; the last bin is open above."""
OUTCOME_COLOURS = {"success": "tab:green", "collision": "tab:red", "timeout": "tab:orange",
                   "gave_up": "tab:purple", "error": "black"}


def _fmt(value: float, digits: int = 2) -> str:
    return "–" if value is None or math.isnan(value) else f"{value:.{digits}f}"


def _share(count: int, runs: int) -> str:
    return f"{100 * count / runs:.1f} %" if runs else "–"


def _spare_bin(spare: float) -> str:
    k = max(bisect_right(SPARE_BINS_M, spare) - 1, 0)
    if k + 1 < len(SPARE_BINS_M):
        return f"{SPARE_BINS_M[k]:.2f}–{SPARE_BINS_M[k + 1]:.2f}"
    return f"≥ {SPARE_BINS_M[k]:.2f}"


def spare_groups(rows: list[dict], cases: Mapping[str, Case]
                 ) -> dict[str, dict[str, list[dict]]]:
    """Rows by navigator, then by bin of room to spare (``SPARE_BINS_M``, labelled like
    "0.05–0.10", in increasing order; empty bins left out)."""
    spare = {row["case"]: cases[row["case"]].spare_m for row in rows}
    out: dict[str, dict[str, list[dict]]] = {}
    for navigator, group in by_navigator(rows).items():
        bins = out.setdefault(navigator, {})
        for row in sorted(group, key=lambda r: spare[r["case"]]):
            bins.setdefault(_spare_bin(spare[row["case"]]), []).append(row)
    return out


def _by_spare(rows: list[dict], cases: Mapping[str, Case]) -> list[str]:
    lines = ["", "## By the room to spare", "",
             "Room to spare: how far the widest way from start to goal keeps the footprint "
             "from every wall and static obstacle where it is tightest (m, each side; the "
             "grid planner's clearance less the footprint's half-width).", "",
             "| navigator | room to spare m | runs | success | 95 % interval | collisions at "
             "fault | collisions not at fault | timeouts | gave up |",
             "|---|---|--:|--:|---|--:|--:|--:|--:|"]
    for navigator, bins in spare_groups(rows, cases).items():
        for label, members in bins.items():
            t = tally(members)
            lo, hi = t.interval
            lines.append(f"| {navigator} | {label} | {t.runs} | {100 * t.success_rate:.1f} % | "
                         f"{100 * lo:.1f}–{100 * hi:.1f} % | {t.collisions_at_fault} | "
                         f"{t.collisions_not_at_fault} | {t.timeouts} | {t.gave_up} |")
    return lines


def markdown(rows: list[dict], cases: Mapping[str, Case], title: str = "Sweep report") -> str:
    """The text of ``report.md`` (without the worst-run list when there are no rows);
    ``cases`` holds every row's case by name."""
    lines = [f"# {title}", "",
             f"{len(rows)} runs. Success: goal reached without contact; the interval is the "
             "95 % Wilson score interval. A collision is at fault when the footprint was "
             "moving towards what it touched. Path ratio: driven path over the shortest way "
             "(successful runs).", "",
             "| family | navigator | runs | success | 95 % interval | collisions at fault | "
             "collisions not at fault | timeouts | gave up | errors | median min clearance m "
             "| median path ratio |",
             "|---|---|--:|--:|---|--:|--:|--:|--:|--:|--:|--:|"]
    for (family, navigator), group in groups(rows).items():
        t: Tally = tally(group)
        lo, hi = t.interval
        lines.append(f"| {family} | {navigator} | {t.runs} | {100 * t.success_rate:.1f} % | "
                     f"{100 * lo:.1f}–{100 * hi:.1f} % | {t.collisions_at_fault} | "
                     f"{t.collisions_not_at_fault} | {t.timeouts} | {t.gave_up} | {t.errors} | "
                     f"{_fmt(t.median_clearance_m)} | {_fmt(t.median_path_ratio)} |")
    lines += ["", "## All families", "",
              "| navigator | runs | success | 95 % interval | at fault: static and walls | "
              "at fault: movers | not at fault | timeouts | gave up | errors | median path "
              "ratio |",
              "|---|--:|--:|---|--:|--:|--:|--:|--:|--:|--:|"]
    for navigator, group in by_navigator(rows).items():
        t = tally(group)
        lo, hi = t.interval
        movers = t.collisions_at_fault_movers
        static = t.collisions_at_fault - movers
        lines.append(f"| {navigator} | {t.runs} | {100 * t.success_rate:.1f} % | "
                     f"{100 * lo:.1f}–{100 * hi:.1f} % | {static} ({_share(static, t.runs)}) | "
                     f"{movers} ({_share(movers, t.runs)}) | {t.collisions_not_at_fault} | "
                     f"{t.timeouts} | {t.gave_up} | {t.errors} | {_fmt(t.median_path_ratio)} |")
    lines += _by_spare(rows, cases)
    lines += ["", f"## Worst {min(WORST_SHOWN, len(rows))} runs", ""]
    for row in worst(rows, WORST_SHOWN):
        contact = row["contact"]
        what = (f", contact with {contact['with']} ({contact['kind']}) at "
                f"{contact['t_s']:.1f} s, {'at fault' if contact['at_fault'] else 'not at fault'}"
                if contact else "")
        faults = "".join(f" --fault {f}" for f in row["faults"])
        faults += " --side-rangers" if row.get("side_rangers") else ""
        lines.append(f"- `{row['case']}` {row['navigator']}: {row['outcome']}{what}, min "
                     f"clearance {_fmt(row['min_clearance_m'])} m — "
                     f"`ugv sim cases/{row['case']}.toml --inprocess --navigator {row['navigator']}"
                     f" --profile {row['profile']}{faults}`")
    return "\n".join(lines) + "\n"


def _draw_case(ax: object, case: Case, row: dict) -> None:
    from matplotlib.patches import Circle as CirclePatch
    from matplotlib.patches import Polygon as PolygonPatch
    from matplotlib.patches import Rectangle

    from hil_emulator.world import Circle, Static

    scenario = case.scenario()
    b = scenario.bounds
    ax.add_patch(Rectangle((b.xmin, b.ymin), b.xmax - b.xmin, b.ymax - b.ymin, fill=False,
                           lw=1.5, ec="black"))
    for ob in scenario.obstacles:
        static = isinstance(ob.motion, Static)
        style = {"fc": "0.55", "ec": "0.3"} if static else {"fc": "none", "ec": "tab:blue",
                                                            "ls": "--"}
        shape = ob.shape
        if isinstance(shape, Circle):
            ax.add_patch(CirclePatch((shape.cx, shape.cy), shape.radius, **style))
        else:
            ax.add_patch(PolygonPatch(shape.vertices, closed=True, **style))
    plan = case.plan
    ax.plot([p[0] for p in plan], [p[1] for p in plan], ls="--", lw=0.8, c="0.4")
    path = row["path"]
    if path:
        ax.plot([p[0] for p in path], [p[1] for p in path], lw=1.2,
                c=OUTCOME_COLOURS[row["outcome"]])
    ax.plot(scenario.start.x, scenario.start.y, "o", c="black", ms=4)
    gx, gy = scenario.goal
    ax.add_patch(CirclePatch((gx, gy), scenario.goal_tolerance_m, fill=False, ec="tab:green"))
    if row["contact"]:
        ax.plot(*row["contact"]["point"], "x", c="tab:red", ms=8, mew=2)
    ax.set_xlim(b.xmin, b.xmax)
    ax.set_ylim(b.ymin, b.ymax)
    ax.set_aspect("equal")
    ax.set_xticks([])
    ax.set_yticks([])
    fault = "" if row["at_fault"] is None else (" at fault" if row["at_fault"] else " not at fault")
    ax.set_title(f"{row['case']} {row['navigator']}\n{row['outcome']}{fault}, "
                 f"clearance {_fmt(row['min_clearance_m'])} m", fontsize=7)


def _error_bars(tallies: list[Tally]) -> list[list[float]]:
    """Matplotlib's ``yerr`` of the success rates: how far each 95 % interval reaches below
    and above its rate (never negative, though rounding may put a bound past its rate)."""
    return [[max(0.0, t.success_rate - t.interval[0]) for t in tallies],
            [max(0.0, t.interval[1] - t.success_rate) for t in tallies]]


def dashboard(rows: list[dict], cases: Mapping[str, Case], path: Path) -> None:
    """Draw ``dashboard.png`` (see the module docstring) into ``path``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig = plt.figure(figsize=(16, 15))
    grid = fig.add_gridspec(4, 4, height_ratios=[1.2, 1, 1, 1])
    ax_rate = fig.add_subplot(grid[0, :2])
    by_group = groups(rows)
    families = list(dict.fromkeys(f for f, _ in by_group))
    navigators = list(dict.fromkeys(n for _, n in by_group))
    width = 0.8 / max(1, len(navigators))
    for k, navigator in enumerate(navigators):
        xs, tallies = [], []
        for i, family in enumerate(families):
            if (family, navigator) in by_group:
                xs.append(i - 0.4 + (k + 0.5) * width)
                tallies.append(tally(by_group[family, navigator]))
        ax_rate.bar(xs, [t.success_rate for t in tallies], width, yerr=_error_bars(tallies),
                    capsize=3, label=navigator)
    ax_rate.set_xticks(range(len(families)), families)
    ax_rate.set_ylim(0.0, 1.0)
    ax_rate.set_ylabel("success rate (95 % Wilson interval)")
    ax_rate.legend()
    ax_hist = fig.add_subplot(grid[0, 2])
    for navigator in navigators:
        values = [r["min_clearance_m"] for r in rows
                  if r["navigator"] == navigator and r["min_clearance_m"] is not None]
        ax_hist.hist(values, bins=20, alpha=0.6, label=navigator)
    ax_hist.set_xlabel("minimum clearance (m)")
    ax_hist.set_ylabel("runs")
    ax_hist.legend()
    ax_spare = fig.add_subplot(grid[0, 3])
    labels = [_spare_bin(edge) for edge in SPARE_BINS_M]
    for navigator, bins in spare_groups(rows, cases).items():
        xs = [labels.index(label) for label in bins]
        tallies = [tally(members) for members in bins.values()]
        ax_spare.errorbar(xs, [t.success_rate for t in tallies], yerr=_error_bars(tallies),
                          marker="o", capsize=3, label=navigator)
    ax_spare.set_xticks(range(len(labels)), labels, rotation=45, ha="right", fontsize=8)
    ax_spare.set_xlabel("room to spare, each side (m)")
    ax_spare.set_ylim(0.0, 1.0)
    ax_spare.set_ylabel("success rate")
    ax_spare.legend(fontsize=8)
    for k, row in enumerate(worst(rows, WORST_SHOWN)):
        _draw_case(fig.add_subplot(grid[1 + k // 4, k % 4]), cases[row["case"]], row)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


def write_report(rows: list[dict], cases: Mapping[str, Case], directory: Path,
                 title: str = "Sweep report") -> Path:
    """Write the report directory (see the module docstring); returns ``report.md``'s path."""
    directory.mkdir(parents=True, exist_ok=True)
    for row in worst(rows, WORST_SHOWN):
        write_case(cases[row["case"]], directory / "cases" / f"{row['case']}.toml")
    dashboard(rows, cases, directory / "dashboard.png")
    report = directory / "report.md"
    report.write_text(markdown(rows, cases, title), encoding="utf-8")
    return report
