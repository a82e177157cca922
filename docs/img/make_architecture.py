"""Draw docs/img/architecture.png: the packages of starsph and the data flow of one step.

Run from anywhere with a Python that has matplotlib (a project dependency):

    python docs/img/make_architecture.py

The picture is hand-placed boxes and arrows; edit the tables below and rerun when the
architecture changes (docs/design.md describes the same structure in words).
"""
from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.patches import FancyArrowPatch, FancyBboxPatch  # noqa: E402

OUT = Path(__file__).with_name("architecture.png")

# colours by role
C_ENTRY = "#dbe9f6"     # user-facing: CLI, configuration, driver
C_SETUP = "#e8f3e0"     # initial conditions, reference solutions, reports
C_STAGE = "#fde9c9"     # the stages of one derivative evaluation
C_STEP = "#f7d9d9"      # the steppers
C_STATE = "#ece4f3"     # run state and the field registry
C_IO = "#e0f0ef"        # files
EDGE = "#444444"


def box(ax, x, y, w, h, title, body="", colour="white", title_size=10.5, body_size=8.3,
        lw=1.2, radius=0.015):
    """A rounded box with (x, y) its lower-left corner; returns its centre and size."""
    ax.add_patch(FancyBboxPatch((x, y), w, h, boxstyle=f"round,pad=0,rounding_size={radius}",
                                facecolor=colour, edgecolor=EDGE, linewidth=lw))
    if body:
        ax.text(x + w / 2, y + h - 0.012, title, ha="center", va="top", fontsize=title_size,
                fontweight="bold")
        ax.text(x + w / 2, y + h - 0.043, body, ha="center", va="top", fontsize=body_size,
                linespacing=1.25)
    else:
        ax.text(x + w / 2, y + h / 2, title, ha="center", va="center", fontsize=title_size,
                fontweight="bold")
    return (x, y, w, h)


def arrow(ax, start, end, text="", colour=EDGE, style="-|>", offset=(0.0, 0.012), lw=1.3,
          connection="arc3,rad=0", fontsize=7.8, text_at=0.5):
    ax.add_patch(FancyArrowPatch(start, end, arrowstyle=style, mutation_scale=12, color=colour,
                                 linewidth=lw, connectionstyle=connection, shrinkA=0, shrinkB=0))
    if text:
        tx = start[0] + text_at * (end[0] - start[0]) + offset[0]
        ty = start[1] + text_at * (end[1] - start[1]) + offset[1]
        ax.text(tx, ty, text, ha="center", va="bottom", fontsize=fontsize, color="#222222",
                bbox=dict(facecolor="white", edgecolor="none", pad=0.6, alpha=0.9))


def main() -> None:
    fig = plt.figure(figsize=(16, 10.4), dpi=110)
    ax = fig.add_axes([0, 0, 1, 1])
    ax.set_xlim(0, 1)
    ax.set_ylim(0, 1)
    ax.axis("off")
    ax.text(0.5, 0.982, "starsph: packages and the data flow of one step", ha="center",
            va="top", fontsize=15, fontweight="bold")

    # -- top row: from the command line to a running Simulation ---------------------------
    cli = box(ax, 0.02, 0.80, 0.14, 0.125, "cli.py",
              "starsph new | run | info\n| bench (bench.py)", C_ENTRY)
    cfg = box(ax, 0.195, 0.80, 0.19, 0.125, "config/",
              "RunConfig (schema.py) from the\nproblems and declared physics\nunits, commented YAML, --set",
              C_ENTRY)
    phys = box(ax, 0.42, 0.80, 0.165, 0.125, "physics.py + units.py",
               "Physics: every parameter\nin code units (G = 1, mu_0 = 1)",
               C_ENTRY)
    prob = box(ax, 0.62, 0.80, 0.15, 0.125, "problems/",
               "initial conditions, config\nmodels, report figures\nics/  exact/  render/", C_SETUP)
    drv = box(ax, 0.815, 0.80, 0.165, 0.125, "driver.py",
              "time loop to each output\nsnapshots, .ev rows, checks\nrestart, report", C_ENTRY)

    y_top = 0.80 + 0.0625
    arrow(ax, (0.16, y_top), (0.195, y_top), "YAML")
    arrow(ax, (0.385, y_top), (0.42, y_top), "resolve")
    arrow(ax, (0.585, y_top), (0.62, y_top), "Physics")
    arrow(ax, (0.77, y_top), (0.815, y_top), "SimState")

    # -- the Simulation with its stages -------------------------------------------------------
    sim_x, sim_y, sim_w, sim_h = 0.02, 0.325, 0.885, 0.43
    ax.add_patch(FancyBboxPatch((sim_x, sim_y), sim_w, sim_h,
                                boxstyle="round,pad=0,rounding_size=0.02", facecolor="#fbfbf6",
                                edgecolor=EDGE, linewidth=1.6))
    ax.text(sim_x + 0.012, sim_y + sim_h - 0.012,
            "integrate/: the step driver (Simulation, simulation.py, is its facade)", ha="left", va="top",
            fontsize=12, fontweight="bold")
    ax.text(sim_x + 0.012, sim_y + sim_h - 0.045,
            "stages.py: one evaluation of every rate, an ordered list of stages built for the "
            "run's physics (jitted passes on plain arrays)", ha="left", va="top", fontsize=9,
            style="italic")
    arrow(ax, (0.86, 0.80), (0.86, sim_y + sim_h), "advance to\nthe next output",
          offset=(-0.05, -0.018))

    stages = [
        ("order", "tree/\nwrap into box,\nMorton sort,\nradix tree"),
        ("density", "density.py\nh-rho Newton,\nOmega, div v,\ncurl v, d(div v)/dt"),
        ("EOS", "eos/\nP, c_s (barotropic: T);\nmhd/: B = rho B/rho\n+ B_ext"),
        ("switches", "forces/switches.py\nCullen & Dehnen\nalpha"),
        ("gravity", "gravity/\nzeta, quadrupoles,\ntree walk:\na, phi"),
        ("forces", "forces/force_loop.py\nhydro, AV, cond.,\nSPMHD, cleaning;\nmhd/: Borve; heating"),
        ("sinks", "sinks/coupling.py\nsink potential,\ndt near sinks"),
        ("timestep", "constraints.py\nCourant/force,\nsink, dt_max"),
    ]
    n = len(stages)
    sx0, sw, gap, sy, sh = 0.033, 0.091, 0.0175, 0.545, 0.125
    centres = []
    for k, (title, body) in enumerate(stages):
        x = sx0 + k * (sw + gap)
        box(ax, x, sy, sw, sh, title, body, C_STAGE, title_size=10, body_size=7.7)
        centres.append(x + sw / 2)
        if k:
            arrow(ax, (x - gap, sy + sh / 2), (x, sy + sh / 2))

    # -- the steppers ----------------------------------------------------------------------
    steppers = [
        ("global_step.py",
         "kick-drift-kick over the evolved pairs (evolved.py:\nv, u, B/rho, psi); then the "
         "operator splits (radiation)"),
        ("block_step.py",
         "power-of-two bins in 2^30 ticks per block; Saitoh &\nMakino limiter, wake-up; "
         "splits at the block's end"),
        ("sinks/drift.py",
         "sink-gas and sink-sink gravity on substeps\n(sinks/dynamics.py); accretion after each"),
    ]
    tx0, tw, tgap, ty, th = 0.033, 0.273, 0.0165, 0.36, 0.11
    for k, (title, body) in enumerate(steppers):
        box(ax, tx0 + k * (tw + tgap), ty, tw, th, title, body, C_STEP, title_size=10,
            body_size=8)
    arrow(ax, (0.46, ty + th), (0.46, sy), "each stepper runs the stages for its active "
          "particles; diagnostics.py: .ev, health", offset=(0.0, -0.008), style="<|-|>")

    # -- state and registry (bottom left) -------------------------------------------------
    state = box(ax, 0.02, 0.05, 0.30, 0.205, "run state",
                "state.py: SimState (time, step, dt_next, box, header)\n"
                "particles.py: ParticleSet, structure of arrays\n"
                "sinks/sinkset.py: SinkSet\n\n"
                "fields.py: the field registry (name, Phantom and\n"
                "GADGET names, units, dtype, restart?), SINK_COLUMNS\n"
                "physics_registry.py: each physics' declaration\n"
                "(section, fields, stages, pairs, constraints, .ev)", C_STATE, body_size=8.2)
    # -- files (bottom right) ------------------------------------------------------------
    io = box(ax, 0.40, 0.05, 0.58, 0.205, "io/ and the run directory",
             "io/ writer, restart, api: <name>_NNNNN.h5, one file, two views of the same data:\n"
             "Phantom-style /header, /particles, /sinks  +  GADGET-style /Header, /Units,\n"
             "/PartType0, /PartType5 (hard links to the same datasets)\n"
             "+ /starsph_state (step, dt_next, box, resolved config): each snapshot is a\n"
             "full restart dump, written atomically, with a checksum per dataset\n"
             "io/evfile.py: <name>01.ev (Phantom .ev format)    sinks/log.py: <name>_sinks.txt\n"
             "the CLI's <name>.log and each problem's PNG report",
             C_IO, body_size=8.2)

    arrow(ax, (0.17, sim_y), (0.17, 0.255), "arrays in place", style="<|-|>",
          offset=(0.0, -0.01))
    arrow(ax, (0.69, sim_y), (0.69, 0.255), "written at outputs", offset=(0.0, -0.01))
    arrow(ax, (0.32, 0.15), (0.40, 0.15), "registry", style="<|-|>", offset=(0.0, 0.005))
    # restart path: from the files back to the driver, up the right margin
    arrow(ax, (0.945, 0.255), (0.945, 0.80), "--restart:\nnewest valid\nsnapshot",
          offset=(0.0, -0.03), colour="#7a3b3b", fontsize=7.5)

    # legend
    items = [(C_ENTRY, "entry, configuration"), (C_SETUP, "set-ups and references"),
             (C_STAGE, "stages of one evaluation"), (C_STEP, "steppers"),
             (C_STATE, "state"), (C_IO, "files")]
    for k, (colour, label) in enumerate(items):
        x = 0.05 + k * 0.155
        ax.add_patch(FancyBboxPatch((x, 0.012), 0.018, 0.018, boxstyle="round,pad=0",
                                    facecolor=colour, edgecolor=EDGE, linewidth=0.8))
        ax.text(x + 0.024, 0.021, label, ha="left", va="center", fontsize=8.5)

    fig.savefig(OUT, dpi=110)
    print(f"wrote {OUT}")


if __name__ == "__main__":
    main()
