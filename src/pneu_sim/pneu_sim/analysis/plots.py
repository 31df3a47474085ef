"""Figures of a run in the style of the paper's Fig. 8-11.

Positions ``y_m, y_s``; forces ``f_h, f_e``; contact; valve inputs; and the
histogram of the delay actually experienced.  PNG, labelled axes, SI units
(mm and N for readability).
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from pneu_sim.analysis.metrics import NS_PER_S, RunData


def plot_run(run: RunData, path: Path, title: str = "",
             valve_cmd: tuple[np.ndarray, np.ndarray] | None = None) -> Path:
    """Draw ``run`` to ``path`` (PNG) and return the path."""
    plt = _pyplot()

    m, s = run.master, run.slave
    t0 = int(min(m.stamp_ns[0], s.stamp_ns[0]))
    tm, ts = (m.stamp_ns - t0) / NS_PER_S, (s.stamp_ns - t0) / NS_PER_S
    tc = (run.contact_ns - t0) / NS_PER_S
    rows = 5 if valve_cmd is not None else 4
    fig = plt.figure(figsize=(10, 2.0 * rows + 0.5), constrained_layout=True)
    gs = fig.add_gridspec(rows, 2, width_ratios=[3, 1])
    ax = [fig.add_subplot(gs[i, 0]) for i in range(rows)]
    for a in ax[1:]:
        a.sharex(ax[0])
    ax[0].plot(tm, m.position_m * 1e3, label="master $y_m$")
    ax[0].plot(ts, s.position_m * 1e3, "--", label="slave $y_s$")
    ax[0].set_ylabel("position (mm)")
    ax[0].legend(loc="best", fontsize=8)
    ax[1].plot(tm, m.force_N, label="operator $f_h$")
    ax[1].plot(ts, s.force_N, "--", label="environment $f_e$")
    ax[1].set_ylabel("force (N)")
    ax[1].legend(loc="best", fontsize=8)
    ax[2].step(tc, run.contact.astype(float), where="post", color="k")
    ax[2].set_ylabel("contact")
    ax[2].set_yticks([0, 1], ["free", "contact"])
    ax[3].plot(tm, m.force_N, color="C0")
    free = tm < (tc[np.argmax(run.contact)] if run.contact.any() else np.inf)
    ax[3].set_ylim(*_limits(m.force_N[free]))
    ax[3].set_ylabel("$f_h$ (N), zoom")
    if valve_cmd is not None:
        ax[4].plot(tm, valve_cmd[0], label="master $u_m$")
        ax[4].plot(ts, valve_cmd[1], "--", label="slave $u_s$")
        ax[4].set_ylabel("valve input (V)")
        ax[4].legend(loc="best", fontsize=8)
    ax[-1].set_xlabel("time (s)")
    for a in ax:
        a.grid(True, alpha=0.3)
    hx = fig.add_subplot(gs[0:2, 1])
    for label, d in (("master→slave", run.delay_to_slave_ns), ("slave→master", run.delay_to_master_ns)):
        if d.size:
            hx.hist(d / 1e6, bins=40, alpha=0.6, label=label)
    hx.set_xlabel("experienced delay (ms)")
    hx.set_ylabel("samples")
    hx.legend(fontsize=8)
    hx.set_title("receive time − stamp", fontsize=9)
    return _save(fig, path, title)


def _limits(x: np.ndarray) -> tuple[float, float]:
    if x.size == 0:
        return -1.0, 1.0
    lo, hi = float(np.min(x)), float(np.max(x))
    pad = max(0.1, 0.1 * (hi - lo))
    return lo - pad, hi + pad


def _save(fig, path: Path, title: str = "") -> Path:
    """Write ``fig`` (titled ``title`` if given) to the PNG ``path`` whole or not at all, and close it."""
    import matplotlib.pyplot as plt

    if title:
        fig.suptitle(title)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name("." + path.name + ".tmp.png")
    fig.savefig(tmp, dpi=100)
    plt.close(fig)
    tmp.replace(path)
    return path


def _grid(axes, legend_fontsize: int | None = None) -> None:
    """A light grid on each of ``axes``, and its legend at ``legend_fontsize`` if given."""
    for a in axes:
        a.grid(True, alpha=0.3)
        if legend_fontsize is not None:
            a.legend(fontsize=legend_fontsize)


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def plot_hybrid(comparisons: list, path: Path, title: str = "", *,
                elements: tuple[tuple[str, str], ...], band_Hz: tuple[float, float]) -> Path:
    """Bode plots of h11, h12, h21, h22: identified (markers), linearized model (line), paper (dashed).

    ``comparisons`` are :class:`pneu_sim.studies.transparency.Comparison`; one colour each.
    ``elements`` (name, unit) and ``band_Hz`` are the caller's
    (:data:`pneu_sim.studies.transparency.ELEMENTS`, :data:`~pneu_sim.studies.transparency.BAND_HZ`):
    this module sits below the transparency analysis and does not import it.
    """
    plt = _pyplot()
    fig, ax = plt.subplots(2, 4, figsize=(15, 6.5), sharex=True, constrained_layout=True)
    for c_i, cmp in enumerate(comparisons):
        color = f"C{c_i}"
        label = f"{cmp.gains} gains, $T_d$ = {cmp.delay_s:g} s"
        f, fd = cmp.identified.frequencies_Hz, cmp.linear_dense.frequencies_Hz
        for j, (name, unit) in enumerate(elements):
            hi, hl, he = (e.element(name) for e in (cmp.identified, cmp.linear_dense, cmp.ideal_dense))
            ax[0, j].loglog(fd, np.abs(hl), "-", lw=1, color=color, label=f"{label}: linear model, Eq. (12)")
            ax[0, j].loglog(f, np.abs(hi), "o", ms=3.5, color=color, label=f"{label}: identified")
            ax[1, j].semilogx(fd, np.degrees(np.angle(hl)), "-", lw=1, color=color)
            ax[1, j].semilogx(f, np.degrees(np.angle(hi)), "o", ms=3.5, color=color)
            if name != "h22":
                ax[0, j].loglog(fd, np.abs(he), ":", color=color, label=f"{label}: paper, Eq. (13)/(15)")
                ax[1, j].semilogx(fd, np.degrees(np.angle(he)), ":", color=color)
            ax[0, j].set_title(f"${name[0]}_{{{name[1:]}}}$" + ("" if name != "h22" else " (paper: 0)"))
            ax[0, j].set_ylabel(f"|{name}| ({unit})" if unit != "-" else f"|{name}|")
            ax[1, j].set_ylabel(f"phase of {name} (deg)")
            ax[1, j].set_xlabel("frequency (Hz)")
            ax[1, j].set_ylim(-190, 190)
            ax[1, j].set_yticks([-180, -90, 0, 90, 180])
    for a in ax.ravel():
        a.grid(True, which="both", alpha=0.3)
        a.set_xlim(*band_Hz)
    handles, labels = ax[0, 0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="outside lower center", ncol=3, fontsize=8)
    fig.suptitle(title or "Hybrid matrix H (Eq. 9): [f_h, -y_s] = H [y_m, f_e]")
    return _save(fig, path)


def plot_nyquist(curves: list[tuple[str, np.ndarray]], path: Path, title: str = "") -> Path:
    """Nyquist curves of ``L(jw)``, one panel each, on a log-compressed plane.

    Radius ``log10(1 + |L|)``, angle kept; the critical point -1 is at radius
    log10(2).  ``curves``: (label, L over increasing w).
    """
    plt = _pyplot()
    n = len(curves)
    fig, axes = plt.subplots(1, n, figsize=(4.6 * n, 4.9), constrained_layout=True, squeeze=False)
    c = np.log10(2.0)
    t = np.linspace(0, 2 * np.pi, 200)
    for i, ((label, loop), ax) in enumerate(zip(curves, axes[0])):
        r = np.log10(1.0 + np.abs(loop))
        z = r * np.exp(1j * np.angle(loop))
        ax.plot(z.real, z.imag, lw=0.9, color=f"C{i}", label="ω > 0")
        ax.plot(z.real, -z.imag, lw=0.5, ls=":", color=f"C{i}", label="ω < 0")
        ax.plot([-c], [0.0], "kx", ms=9, mew=2, label="−1")
        for dec in (1, 10, 100, 1000):
            rr = np.log10(1.0 + dec)
            ax.plot(rr * np.cos(t), rr * np.sin(t), color="0.8", lw=0.5)
            ax.annotate(f"|L|={dec}", (rr * 0.71, rr * 0.71), fontsize=7, color="0.5")
        ax.set_aspect("equal")
        ax.set_xlabel("Re L  (radius log10(1 + |L|))")
        ax.set_ylabel("Im L  (radius log10(1 + |L|))")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=7, loc="lower left")
        ax.set_title(label, fontsize=9)
    fig.suptitle(title or "Nyquist plots of L(jω) (Eq. 14) and L_d(jω) (Eq. 16), exact delay")
    return _save(fig, path)


def plot_stability(delay_sweeps: list[dict], gain_sweeps: list[dict], path: Path, title: str = "") -> Path:
    """Predicted spectral radius (line) and observed verdict (filled: unstable, open: stable) vs delay and vs C_f."""
    plt = _pyplot()
    ncol = 2 if gain_sweeps else 1
    fig, ax = plt.subplots(1, ncol, figsize=(6.5 * ncol, 5), constrained_layout=True, squeeze=False)
    ax = ax[0]
    for i, sw in enumerate(delay_sweeps):
        d = np.array([r["delay_s"] for r in sw["rows"]])
        rad = np.array([r["spectral_radius"] for r in sw["rows"]])
        unst = np.array([r["observed"] == "unstable" for r in sw["rows"]])
        color = f"C{i}"
        ax[0].plot(d, rad, "-", color=color, label=f"{sw['environment']}, {sw['gains']} gains")
        ax[0].plot(d[unst], rad[unst], "o", color=color, ms=7)
        ax[0].plot(d[~unst], rad[~unst], "o", mfc="none", color=color, ms=7)
    ax[0].set_xscale("symlog", linthresh=0.01)
    ax[0].axhline(1.0, color="k", lw=0.8)
    ax[0].set_xlabel("one-way delay $T_d$ (s)")
    ax[0].set_ylabel("spectral radius of the 500 Hz loop in contact")
    ax[0].set_title("vs delay (line: linear prediction; markers: simulator,\nfilled = sustained oscillation)",
                    fontsize=10)
    for i, sw in enumerate(gain_sweeps):
        cf = np.array([r["force_gain_V_per_N"] for r in sw["rows"]])
        rad = np.array([r["spectral_radius"] for r in sw["rows"]])
        unst = np.array([r["observed"] == "unstable" for r in sw["rows"]])
        color = f"C{i + len(delay_sweeps)}"
        ax[1].plot(cf, rad, "-", color=color,
                   label=f"{sw['environment']}, $T_d$ = {sw['delay_s']:g} s, $C_y$ = {sw['position_gain_V_per_m']:g} V/m")
        ax[1].plot(cf[unst], rad[unst], "o", color=color, ms=7)
        ax[1].plot(cf[~unst], rad[~unst], "o", mfc="none", color=color, ms=7)
        if sw["predicted_critical_V_per_N"] is not None:
            ax[1].axvline(sw["predicted_critical_V_per_N"], color=color, ls="--", lw=0.8)
    if gain_sweeps:
        ax[1].axhline(1.0, color="k", lw=0.8)
        ax[1].set_xlabel("force gain $C_f$ (V/N)")
        ax[1].set_ylabel("spectral radius")
        ax[1].set_title("vs $C_f$ (dashed: predicted critical $C_f$)", fontsize=10)
    for a in ax:
        a.grid(True, which="both", alpha=0.3)
        if a.get_legend_handles_labels()[0]:
            a.legend(fontsize=8)
    return _save(fig, path, title)


def plot_boundary(boundary_rows: list[dict], gain_rows: list[dict], path: Path, title: str = "") -> Path:
    """Largest stable delay vs hose length (one panel per environment, a line per friction level) and
    the largest stable C_f vs hose length.

    ``boundary_rows``: :func:`pneu_sim.studies.rig_study.boundary`; ``gain_rows``:
    :func:`pneu_sim.studies.rig_study.force_gain_boundary`.  A boundary at the first
    grid delay that is already unstable is drawn at -0.05 s ("unstable at 0 s");
    the grid's largest value means "stable over the whole grid" (a lower bound).
    """
    plt = _pyplot()
    envs = sorted({r["environment"] for r in boundary_rows}, reverse=True)
    fig, ax = plt.subplots(1, len(envs) + 1, figsize=(6 * (len(envs) + 1), 5), constrained_layout=True)
    none_y = -0.05
    frictions = sorted({r["friction"] for r in boundary_rows})
    markers = ("o", "s", "^", "D", "v")
    top = max(max(r["delays_s"]) for r in boundary_rows)
    for i, env in enumerate(envs):
        a = ax[i]
        for j, fr in enumerate(frictions):
            rows = sorted((r for r in boundary_rows if r["environment"] == env and r["friction"] == fr),
                          key=lambda r: r["hose_m"])
            y = [none_y if r["largest_stable_s"] is None else r["largest_stable_s"] for r in rows]
            a.plot([r["hose_m"] for r in rows], np.array(y) + 0.012 * (j - 1), marker=markers[j % len(markers)],
                   color=f"C{j}", label=f"simulator, friction x{fr:g} of rig.yaml")
        rows = sorted((r for r in boundary_rows if r["environment"] == env and r["friction"] == frictions[0]),
                      key=lambda r: r["hose_m"])
        a.plot([r["hose_m"] for r in rows],
               [none_y if r["largest_stable_linear_s"] is None else r["largest_stable_linear_s"] for r in rows],
               "k--", lw=2, alpha=0.6, label="linear model (hoses, leakage; no friction)")
        a.axhline(0.0, color="k", lw=0.6)
        a.set_ylim(none_y - 0.05, top + 0.08)
        a.set_xlabel("hose length, both chambers (m)")
        a.set_ylabel("largest stable one-way delay of the grid (s)")
        a.set_title(f"{env}: held in contact, 4ch, exp gains, rig model\n(grid up to {top:g} s; "
                    f"{none_y:g}: unstable at 0 s)", fontsize=10)
    a = ax[-1]
    hoses = [r["hose_m"] for r in gain_rows]
    keys = sorted(gain_rows[0]["critical_linear_V_per_N"]) if gain_rows else []
    for k, key in enumerate(keys):
        crit = [r["critical_linear_V_per_N"][key] for r in gain_rows]
        a.plot(hoses, [np.nan if c is None else c for c in crit], "--", marker="o", color=f"C{k + 3}",
               label=f"linear model, $T_d$ = {key} s (bisection)")
    okeys = sorted(gain_rows[0]["largest_stable_observed_V_per_N"]) if gain_rows else []
    for k, key in enumerate(okeys):
        obs = [r["largest_stable_observed_V_per_N"][key] for r in gain_rows]
        a.plot(hoses, [0.0 if o is None else o for o in obs], "-", marker="s", color=f"C{k + 5}",
               label=f"simulator (rig friction), $T_d$ = {key} s: largest stable of the grid")
    if gain_rows:
        grid = gain_rows[0]["force_gains_V_per_N"]
        a.axhline(0.5, color="k", lw=0.8, ls=":", label="the paper's experimental $C_f$ = 0.5 V/N")
        a.set_yscale("log")
        a.set_title(f"largest stable $C_f$ ({gain_rows[0]['environment']}, $C_y$ = 500 V/m;\n"
                    f"simulator grid {', '.join(f'{g:g}' for g in grid)} V/N)", fontsize=10)
    a.set_xlabel("hose length, both chambers (m)")
    a.set_ylabel("force gain $C_f$ (V/N)")
    for a in ax:
        a.grid(True, which="both", alpha=0.3)
        a.legend(fontsize=7)
    return _save(fig, path, title)


def plot_contact_pair(runs: list[tuple[str, RunData]], path: Path, title: str = "") -> Path:
    """Environment force and slave position of persistent-contact runs side by side (one colour per run)."""
    plt = _pyplot()
    fig, ax = plt.subplots(2, 1, figsize=(10, 6), sharex=True, constrained_layout=True)
    for i, (label, run) in enumerate(runs):
        t = (run.slave.stamp_ns - run.slave.stamp_ns[0]) / NS_PER_S
        ax[0].plot(t, run.slave.force_N, color=f"C{i}", lw=0.8, label=label)
        ax[1].plot(t, run.slave.position_m * 1e3, color=f"C{i}", lw=0.8, label=label)
    ax[0].set_ylabel("environment force $f_e$ (N)")
    ax[1].set_ylabel("slave position $y_s$ (mm)")
    ax[1].set_xlabel("time (s)")
    _grid(ax, legend_fontsize=8)
    return _save(fig, path, title)


def plot_energy(series: list[tuple[str, np.ndarray, np.ndarray, np.ndarray]], path: Path, title: str = "") -> Path:
    """Passivity observer W (J) and the energy the passivity controller dissipated (J) over time, per side.

    ``series``: ``(label, t_s, W_J, dissipated_J)`` with ``dissipated_J`` at the same times.
    """
    plt = _pyplot()
    fig, ax = plt.subplots(2, 1, figsize=(10, 6), sharex=True, constrained_layout=True)
    for i, (label, t, w, diss) in enumerate(series):
        ax[0].plot(t, w * 1e3, color=f"C{i}", lw=0.8, label=label)
        ax[1].plot(t, diss * 1e3, color=f"C{i}", lw=1.2, label=label)
    ax[0].axhline(0.0, color="k", lw=0.6)
    ax[0].set_yscale("symlog", linthresh=1e-3)
    ax[0].set_ylabel("observer W (mJ)")
    ax[1].set_ylabel("dissipated by the controller (mJ)")
    ax[1].set_xlabel("time (s)")
    _grid(ax, legend_fontsize=8)
    return _save(fig, path, title)


def plot_controllers(rows: list[dict], path: Path, title: str = "") -> Path:
    """Metrics of :func:`pneu_sim.studies.rig_study.controllers` vs delay: one line per architecture and hose length."""
    plt = _pyplot()
    panels = (("free_tracking_rms_mm", "free-motion tracking RMS (mm)"),
              ("free_force_peak_N", "free-motion peak $|f_h|$ (N)"),
              ("contact_force_rms_N", "contact $f_h - f_e$ RMS (N)"),
              ("contact_force_mean_N", "mean contact force $f_e$ (N)"))
    envs = sorted({r["environment"] for r in rows}, reverse=True)
    fig, ax = plt.subplots(len(envs), len(panels), figsize=(16, 3.6 * len(envs)), constrained_layout=True,
                           squeeze=False)
    hoses = sorted({r["hose_m"] for r in rows})
    styles = {"4ch": "-", "tdpa": "--"}
    for i, env in enumerate(envs):
        for j, (key, label) in enumerate(panels):
            a = ax[i, j]
            for k, hose in enumerate(hoses):
                for arch, ls in styles.items():
                    sel = sorted((r for r in rows if r["environment"] == env and r["hose_m"] == hose
                                  and r["architecture"] == arch), key=lambda r: r["delay_s"])
                    if not sel:
                        continue
                    a.plot([r["delay_s"] for r in sel], [r["scenario"][key] for r in sel], ls, marker="o",
                           color=f"C{k}", label=f"{arch}, hose {hose:g} m")
            a.set_xlabel("one-way delay (s)")
            a.set_ylabel(label)
            a.set_title(env, fontsize=10)
            a.grid(True, alpha=0.3)
    ax[0, 0].legend(fontsize=7)
    return _save(fig, path, title)


def plot_displayed(rows: list[dict], path: Path, title: str = "") -> Path:
    """Displayed stiffness and damping against the environment's (:mod:`pneu_sim.studies.displayed`) vs delay.

    One column per environment and grip; top row ``k_d / Re Z_e``, bottom ``b_d / B_e``; a line per
    architecture, hollow markers where the held contact is unstable.  The delay axis is symmetric-log
    (0 s included).
    """
    plt = _pyplot()
    groups = list(dict.fromkeys((r["environment"], r["grip"]) for r in rows))
    archs = list(dict.fromkeys(r["architecture"] for r in rows))
    fig, ax = plt.subplots(2, len(groups), figsize=(4.2 * len(groups), 7.0), constrained_layout=True,
                           squeeze=False)
    styles = ("-", "--", ":", "-.")
    for j, (env, grip) in enumerate(groups):
        for i, (key, label) in enumerate((("stiffness_ratio", "displayed stiffness $k_d$ / Re $Z_e$"),
                                          ("damping_ratio", "displayed damping $b_d$ / $B_e$"))):
            a = ax[i, j]
            for k, arch in enumerate(archs):
                sel = sorted((r for r in rows if (r["environment"], r["grip"]) == (env, grip)
                              and r["architecture"] == arch and r[key] is not None), key=lambda r: r["delay_s"])
                if not sel:
                    continue
                d = [r["delay_s"] for r in sel]
                v = [r[key] for r in sel]
                a.plot(d, v, styles[k % len(styles)], color=f"C{k}", label=arch)
                for x, y, r in zip(d, v, sel):
                    stable = r["observed"] == "stable"
                    a.plot([x], [y], "o", color=f"C{k}", mfc=f"C{k}" if stable else "none")
            shown = [r[key] for r in rows if (r["environment"], r["grip"]) == (env, grip) and r[key] is not None]
            if shown and max(abs(v) for v in shown) > 0.2:  # the ideal (1) drawn where it does not flatten the data
                a.axhline(1.0, color="k", lw=0.8, alpha=0.5)
            a.set_xscale("symlog", linthresh=0.01)
            a.set_xlim(0.0, 1.2 * max(r["delay_s"] for r in rows) or 1.0)
            a.set_xlabel("one-way delay (s)")
            a.set_ylabel(label)
            a.set_title(f"{env}, {grip} grip (ideal: 1)", fontsize=10)
            a.grid(True, alpha=0.3)
    ax[0, 0].legend(fontsize=8, title="filled: held contact stable", title_fontsize=7)
    return _save(fig, path, title)


def plot_sweep_map(rows: list[dict], path: Path, x: str = "delay_s", y: str = "grip", facet: str = "architecture",
                   title: str = "") -> Path:
    """A stability map of a sweep (:func:`pneu_sim.studies.sweep.sweep`'s rows): one panel per value of
    ``facet``, the cells over ``x`` (numeric) and ``y`` (categories), filled green where the simulator held
    stable, red where it did not (grey: too short to judge); a black ring where the sampled-data model
    predicts instability, and its boundary (the last predicted-stable ``x`` of each ``y``) as a black line.
    Rows sharing ``x``, ``y`` and ``facet`` (other axes) are stacked as small offsets along ``y``.
    """
    plt = _pyplot()
    facets = list(dict.fromkeys(r[facet] for r in rows))
    ys = list(dict.fromkeys(r[y] for r in rows))
    others = sorted({tuple((k, r[k]) for k in r if k not in (x, y, facet) and k in _SWEEP_AXES) for r in rows})
    fig, axes = plt.subplots(1, len(facets), figsize=(5.5 * len(facets), 1.2 + 0.9 * len(ys) * max(1, len(others))),
                             constrained_layout=True, squeeze=False)
    color = {"stable": "tab:green", "unstable": "tab:red", None: "0.7"}
    for ax, fv in zip(axes[0], facets):
        for j, yv in enumerate(ys):
            for k, other in enumerate(others):
                off = (k - (len(others) - 1) / 2) * 0.8 / max(1, len(others))
                sel = sorted((r for r in rows if r[facet] == fv and r[y] == yv
                              and tuple((a, r[a]) for a, _ in other) == other), key=lambda r: r[x])
                if not sel:
                    continue
                xs = [r[x] for r in sel]
                ax.scatter(xs, [j + off] * len(sel), s=90, c=[color[r["observed"]] for r in sel], marker="s",
                           edgecolors="none", zorder=2)
                bad = [r[x] for r in sel if r["predicted"] != "stable"]
                ax.scatter(bad, [j + off] * len(bad), s=150, facecolors="none", edgecolors="black", linewidths=1.2,
                           zorder=3)
                stable_pred = [r[x] for r in sel if r["predicted"] == "stable"]
                edge = max(stable_pred) if stable_pred else min(xs) - (xs[1] - xs[0] if len(xs) > 1 else 0.05)
                ax.plot([edge, edge], [j + off - 0.35 / max(1, len(others)), j + off + 0.35 / max(1, len(others))],
                        color="black", lw=2.0, zorder=4)
        ax.set_yticks(range(len(ys)), [str(v) for v in ys])
        ax.set_ylim(-0.6, len(ys) - 0.4)
        ax.set_xlabel({"delay_s": "one-way delay (s)", "hose_slave_m": "slave hose (m)"}.get(x, x))
        ax.set_ylabel(y)
        ax.set_title(f"{facet} {fv}")
        ax.grid(True, alpha=0.3)
    handles = [plt.Line2D([], [], marker="s", ls="", color=color["stable"], label="simulator: stable"),
               plt.Line2D([], [], marker="s", ls="", color=color["unstable"], label="simulator: unstable"),
               plt.Line2D([], [], marker="o", ls="", mfc="none", mec="black", label="linear model: unstable"),
               plt.Line2D([], [], color="black", lw=2, label="linear model: last stable")]
    axes[0][-1].legend(handles=handles, fontsize=8, loc="best")
    if others and len(others) > 1:
        fig.text(0.01, 0.01, "rows within a band: " + "; ".join(", ".join(f"{a}={v}" for a, v in o) for o in others),
                 fontsize=7)
    return _save(fig, path, title)


_SWEEP_AXES = ("environment", "delay_s", "architecture", "gains", "grip", "hose_slave_m", "plant")
