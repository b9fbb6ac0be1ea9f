"""Figures of the gallery, one function per paper figure, each taking the dict of its ``check_*`` function.

Every function returns a matplotlib Figure (never shown), so notebook 06
displays exactly what ``make_gallery.py`` writes to docs/gallery/*.png.
"""
from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure
from matplotlib.ticker import NullFormatter

DPI = 80  # the PNGs stay small (< 150 kB) and read well at notebook width

_STYLE = {"F_rep": ("-", "max repulsive"), "F_att": ("--", "max attractive"), "F_mean": (":", "mean"),
          "w_rep": ("-", "max repulsive"), "w_att": ("--", "max attractive"), "w_mean": (":", "mean")}


def _fig(rows, cols, w=4.0, h=3.2):
    fig = Figure(figsize=(w * cols, h * rows), dpi=DPI, layout="constrained")
    return fig, np.atleast_2d(fig.subplots(rows, cols, squeeze=False))


def one_way_limits(limits):
    """Figure 'limit': peak axis deflection of the six one-way limiting cases (bar chart)."""
    fig, axs = _fig(1, 1, 6.4, 4.0)
    ax = axs[0, 0]
    v = limits["_values"]
    ax.bar([f"{k[0]}, nu = {k[1]:g}" for k in v], [x * 1e9 for x in v.values()])
    ax.set(yscale="log", ylabel="peak axis deflection $w(0)$ [nm]", title="one-way limits (paper's figure 'limit')")
    ax.tick_params(axis="x", rotation=30)
    return fig


def dlvo_amplification(amp):
    """Abstract / figure 'osc': peak |F| and |w(0)| with DLVO over those without, against the potential."""
    fig, axs = _fig(1, 2)
    psi = np.array(amp["_potentials"]) * 1e3
    for lab in ("semi-infinite", "thick", "thin"):
        axs[0, 0].plot(psi, [amp["_table"][lab, p / 1e3][0] for p in psi], "o-", label=lab)
        axs[0, 1].plot(psi, [amp["_table"][lab, p / 1e3][1] for p in psi], "o-", label=lab)
    for ax, q in zip(axs[0], ("peak $|F|$", "peak $|w(0)|$")):
        ax.set(xscale="log", yscale="log", xlabel=r"surface potential $\psi$ [mV]",
               ylabel=f"{q} with / without DLVO [-]")
        ax.axhline(10, color="0.6", lw=0.8, ls=":")
        ax.axhline(100, color="0.6", lw=0.8, ls=":")
        ax.legend(fontsize="small", title="layer")
    fig.suptitle("DLVO amplification, A = 1e-20 J, one cycle at 1 Hz (R = 1 mm, D = 50 nm, h0 = 45 nm)",
                 fontsize="medium")
    return fig


def approach_recession(ar):
    """Figures 'app', 'rec': axis pressure components and axis deflection against time."""
    app, rec = ar["_results"]
    fig, axs = _fig(1, 3, 3.8, 3.3)
    for ax, r, name, tag in ((axs[0, 0], app, "approach", "a"), (axs[0, 1], rec, "recession", "b")):
        t = r.time / r.time[-1]
        for k, a in r.pressure_components.items():
            ax.plot(t, np.abs(a), label=k.replace("_", " "))
        ax.plot(t, np.abs(r.pressure), "k-", lw=1.2, label="total")
        ax.set(yscale="log", xlabel="$t / T$ [-]", ylabel="$|p(0, t)|$ [Pa]", title=f"({tag}) {name}: axis pressure")
        ax.legend(fontsize="x-small")
    ax = axs[0, 2]
    ax.plot(app.time / app.time[-1], app.deflection * 1e9, label="approach")
    ax.plot(rec.time / rec.time[-1], rec.deflection * 1e9, "--", label="recession")
    ax.axhline(5.0, color="0.6", lw=0.8, ls=":", label="$D - h_0$")
    ax.set(xlabel="$t / T$ [-]", ylabel="axis deflection $w(0, t)$ [nm]", title="(c) axis deflection")
    ax.legend(fontsize="small")
    fig.suptitle("5 um layer, E = 17.5 MPa, 95 nm -> 5 nm at 2.8 nm/s, A = 1e-21 J, 100 mV (T: duration)",
                 fontsize="medium")
    return fig


def ramp_speeds(rs):
    """Figures 'V_apprec_hd', 'V_apprec_dlvo': |F| and |w(0)| against H_O, the sphere's apex height Z.

    The paper's H_O is the sphere's separation from the origin (the prescribed drive Z), not the deformed
    axis gap h(0) = Z + w(0); panel (a) adds the fastest run against h(0), grey, for comparison.
    """
    runs, freqs = rs["_runs"], rs["_freqs"]
    fig, axs = _fig(2, 2, 4.6, 3.4)
    have = [lab for lab in ("semi-infinite", "thick", "thin") if ("approach", lab, "no DLVO", freqs[0]) in runs]
    for i, f in enumerate(freqs):
        h, F, _, gap = runs["approach", have[0], "no DLVO", f]
        axs[0, 0].plot(h * 1e9, np.abs(F), color=f"C{i}", label=f"{f:g} Hz")
        axs[0, 0].plot(h * 1e9, 6 * np.pi * 1e-3 * 1e-6 * 2 * np.pi * f * 45e-9 / h, "k:", lw=0.8)
        if f == max(freqs):
            axs[0, 0].plot(gap * 1e9, np.abs(F), color="0.6", lw=0.8, label=f"{f:g} Hz against $h(0)$")
        for lab, ls in zip([x for x in have if x != "thin"], ("-", "--")):
            h, _, w, _ = runs["approach", lab, "no DLVO", f]
            axs[0, 1].plot(h * 1e9, np.abs(w) * 1e9, color=f"C{i}", ls=ls,
                           label=f"{lab}, {f:g} Hz" if f >= 1e-3 else None)
    axs[0, 0].set(title=f"(a) no DLVO, {have[0]}: $|F|$ (dotted: $6 \\pi \\mu R^2 V / H_O$)", ylabel="$|F|$ [N]")
    axs[0, 1].set(title="(b) no DLVO: $|w(0)|$, approach", ylabel="$|w(0)|$ [nm]")
    f = max(freqs)
    for lab, c in [(x, c) for x, c in (("semi-infinite", "C0"), ("thick", "C1"), ("thin", "C2")) if x in have]:
        for dl, lw in (("strong DLVO", 2.0), ("moderate DLVO", 1.0)):
            for kind, ls in (("approach", "-"), ("recession", "--")):
                h, F, w, _ = runs[kind, lab, dl, f]
                name = f"{lab}, {dl.split()[0]}" if kind == "approach" else None
                axs[1, 0].plot(h * 1e9, np.abs(F), color=c, lw=lw, ls=ls, label=name)
                axs[1, 1].plot(h * 1e9, np.abs(w) * 1e9, color=c, lw=lw, ls=ls)
    axs[1, 0].set(title=f"(c) DLVO, {f:g} Hz: $|F|$ (dashed: recession)", ylabel="$|F|$ [N]")
    axs[1, 1].set(title=f"(d) DLVO, {f:g} Hz: $|w(0)|$ (dashed: recession)", ylabel="$|w(0)|$ [nm]")
    for ax in axs.flat:
        ax.set(xscale="log", yscale="log", xlabel="sphere height $H_O = Z$ [nm]")
        if ax.get_legend_handles_labels()[1]:
            ax.legend(fontsize="x-small")
    fig.suptitle("approach and recession at V = 2 pi f h0 (R = 1 mm, 95 nm <-> 5 nm, E = 17.5 MPa, nu = 0.45)",
                 fontsize="medium")
    return fig


def startup_transient(hf):
    """Figure '1e3Hz_D_10nm_h0_1nm': force, axis pressure and axis deflection from rest."""
    r, _ = hf["_results"]
    fig, axs = _fig(3, 1, 7.0, 1.9)
    cycles = r.time * r.scene.motion.frequency
    for ax, y, scale, label, key in (
            (axs[0, 0], r.force, 1e-6, r"$F$ [$\mu$N]", "force settled from cycle"),
            (axs[1, 0], r.pressure, 1e3, "$p(0, t)$ [kPa]", "axis pressure settled from cycle"),
            (axs[2, 0], r.deflection, 1e-9, "$w(0, t)$ [nm]", "axis deflection settled from cycle")):
        ax.plot(cycles, np.asarray(y) / scale, lw=0.8)
        ax.axvline(hf[key] - 1, color="C3", lw=1.0, ls="--", label=f"settled from cycle {hf[key]}")
        ax.set(ylabel=label)
        ax.legend(fontsize="x-small", loc="upper right")
    axs[2, 0].set(xlabel="time $t f$ [cycles]")
    fig.suptitle("start-up from rest: R = 10 um, D = 10 nm, h0 = 1 nm, 1 kHz,\n"
                 "1 um layer, E = 1 MPa, nu = 0.45, mu = 0.1 Pa s", fontsize="medium")
    return fig


def master_curves(mc):
    """Figure 'G': G' and G'' against D, with G''_rigid and Leroy & Charlaix's first-order G'_1."""
    df = mc["_table"]
    fig, axs = _fig(1, 2, 4.6, 3.6)
    for i, (f, g) in enumerate(df.groupby("frequency")):
        d = g.gap.to_numpy() * 1e9
        axs[0, 0].plot(d, g.G_storage, "o-", ms=3, color=f"C{i}", label=f"{f:g} Hz")
        axs[0, 0].plot(d, mc[f, "first_order"], ":", color=f"C{i}")
        axs[0, 1].plot(d, g.G_loss, "o-", ms=3, color=f"C{i}", label=f"{f:g} Hz")
        axs[0, 1].plot(d, g.G_loss_rigid, ":", color=f"C{i}")
    axs[0, 0].set(title="(a) storage $G'$ (dotted: first order $G'_1$)", ylabel="$G'$ [N/m]")
    axs[0, 1].set(title="(b) loss $G''$ (dotted: rigid $6\\pi\\mu R^2\\omega/D$)", ylabel="$G''$ [N/m]")
    for ax in axs.flat:
        ax.set(xscale="log", yscale="log", xlabel="gap $D$ [nm]")
        ax.legend(fontsize="small")
    fig.suptitle("R = 10 um, 1 um layer, E = 1 MPa, nu = 0.45, mu = 0.1 Pa s (linear response)", fontsize="medium")
    return fig


def _sweep(panels, xs, xlabel, colours, xscale="log", title=""):
    """2 x n panels (force, deflection) x (one per ``panels`` key); ``panels[key][colour_label] = {x: extremes}``."""
    fig, axs = _fig(2, len(panels), 3.6, 3.0)
    for j, (ptitle, series) in enumerate(panels.items()):
        for i, (clab, data) in enumerate(series.items()):
            for row, keys in ((0, ("F_rep", "F_att", "F_mean")), (1, ("w_rep", "w_att", "w_mean"))):
                for key in keys:
                    scale = 1.0 if row == 0 else 1e9
                    y = np.array([abs(data[x][key]) * scale for x in xs])
                    ls, qlab = _STYLE[key]
                    axs[row, j].plot(xs, np.where(y > 0, y, np.nan), ls=ls, color=f"C{i}", marker="o", ms=2.5,
                                     label=f"{clab}" if key.endswith("rep") else None)
        axs[0, j].set(title=ptitle, ylabel="$|F|$ [N]")
        axs[1, j].set(ylabel="$|w(0)|$ [nm]", xlabel=xlabel)
        for ax in axs[:, j]:
            ax.set(xscale=xscale, yscale="log")
        axs[0, j].legend(fontsize="x-small")
    fig.suptitle(f"{title}; solid: max repulsive, dashed: max attractive, dotted: |mean| over one cycle",
                 fontsize="medium")
    return fig


def thickness_sweep(ts):
    """Figure 'F_L'."""
    data, xs, nus = ts["_data"], ts["_scaled"], ts["_nus"]
    cases = dict.fromkeys(dl for dl, _ in data)
    panels = {dl: {f"nu = {nu:g}": data[dl, nu] for nu in nus} for dl in cases}
    return _sweep(panels, xs, r"$\mathcal{L} = L / \sqrt{R D}$ [-]", nus,
                  title="thickness (R = 1 mm, D = 50 nm, h0 = 45 nm, 1 Hz, E = 17.5 MPa)")


def poisson_sweep(ps):
    """Figure 'F_nu'."""
    data, xs = ps["_data"], ps["_nus"]
    labels = sorted({lab for _, lab in data}, key=["semi-infinite", "thick", "thin"].index)
    panels = {dl: {lab: data[dl, lab] for lab in labels} for dl in dict.fromkeys(dl for dl, _ in data)}
    return _sweep(panels, xs, r"Poisson ratio $\nu$ [-]", labels, xscale="linear",
                  title="Poisson ratio (R = 1 mm, D = 50 nm, h0 = 45 nm, 1 Hz, E = 17.5 MPa)")


def hamaker_sweep(hs):
    """Figure 'F_Asfw' (A = 0 drawn at 1e-23 J on the log axis)."""
    data, xs = hs["_data"], hs["_hamakers"]
    labels = sorted({lab for _, lab in data}, key=["semi-infinite", "thick", "thin"].index)
    shown = [x if x > 0 else 1e-23 for x in xs]
    panels = {f"psi = {psi * 1e3:g} mV": {lab: {s: data[psi, lab][x] for s, x in zip(shown, xs)} for lab in labels}
              for psi in hs["_potentials"]}
    return _sweep(panels, shown, "Hamaker constant $A$ [J] (0 at 1e-23)", labels,
                  title="van der Waals (nu = 0.45)")


def potential_sweep(zs):
    """Figure 'F_zeta'."""
    data, xs = zs["_data"], zs["_potentials"]
    labels = sorted({lab for _, lab in data}, key=["semi-infinite", "thick", "thin"].index)
    shown = [x * 1e3 for x in xs]
    panels = {f"A = {a:g} J": {lab: {s: data[a, lab][x] for s, x in zip(shown, xs)} for lab in labels}
              for a in zs["_hamakers"]}
    return _sweep(panels, shown, r"surface potential $\psi$ [mV]", labels, title="double layer (nu = 0.45, 1 mM)")


def quasi_steady(qs):
    """Figures 'F_vs_t', 'F_vs_H0', 'l_vs_H0': the last cycle of the four high-frequency cases.

    The loops are drawn against the paper's H_O, the sphere's height Z above the undeformed interface (the
    drive); the thin grey force loops are the same runs against the deformed axis gap h(0) = Z + w(0). The
    deflection's time course ('l_vs_t_freq') is left out to keep the PNG under 150 kB: its lag and its
    distance from a sinusoid are the page's numbers.
    """
    runs = qs["_runs"]
    cases = [(f, h0) for f in (10.0, 1e3) for h0 in (1e-9, 35e-9)]
    fig, axs = _fig(3, 4, 2.9, 2.2)
    for j, (f, h0) in enumerate(cases):
        title = f"{f:g} Hz, h0 = {h0 * 1e9:g} nm"
        for dl, ls in (("no DLVO", "-"), ("moderate DLVO", "--")):
            r = runs.get((f, h0, dl))
            if r is None:
                continue
            keep = r.time >= r.time[-1] - 1.0 / f * (1 + 1e-9)
            phase = (r.time[keep] - r.time[keep][0]) * f  # 0 .. 1 over the last cycle
            axs[0, j].plot(phase, r.force[keep] * 1e6, ls=ls, label=dl)
            axs[1, j].plot(r.apex_height[keep] * 1e9, r.force[keep] * 1e6, ls=ls)
            axs[2, j].plot(r.apex_height[keep] * 1e9, r.deflection[keep] * 1e9, ls=ls)
            if dl == "no DLVO":
                axs[1, j].plot(r.gap[keep] * 1e9, r.force[keep] * 1e6, color="0.6", lw=0.8, label="against $h(0)$")
        if (f, h0) == (10.0, 1e-9):
            r = qs["_one_way"]
            keep = r.time >= r.time[-1] - 1.0 / f * (1 + 1e-9)
            axs[0, j].plot((r.time[keep] - r.time[keep][0]) * f, r.force[keep] * 1e6, "r:", lw=1.0, label="one-way")
        if (f, h0, "no DLVO") in qs["_failures"]:
            axs[0, j].text(0.5, 0.9, f"no DLVO: {qs['_failures'][f, h0, 'no DLVO']}", transform=axs[0, j].transAxes,
                           ha="center", fontsize="x-small", color="C0")
        axs[0, j].set(title=title, xlabel="$t f$ over the last cycle [-]", ylabel=r"$F$ [$\mu$N]")
        axs[1, j].set(xlabel="sphere height $H_O = Z$ [nm]", ylabel=r"$F$ [$\mu$N]")
        axs[2, j].set(xlabel="sphere height $H_O = Z$ [nm]", ylabel="$w(0)$ [nm]")
        axs[0, j].legend(fontsize="xx-small")
        axs[1, j].legend(fontsize="xx-small")
    fig.suptitle("quasi-steady last cycle: R = 10 um, D = 50 nm, 1 um layer, E = 1 MPa, mu = 0.1 Pa s\n"
                 "(dashed: moderate DLVO; grey: the force against the axis gap h(0) = Z + w(0) instead of Z)", fontsize="medium")
    return fig


def _extreme_lines(ax, xs, rows, colour, label, scale=1.0, keys=("F_rep", "F_att")):
    """One colour: solid max repulsive, dashed max attractive, dotted |mean| (zeros left out on log axes)."""
    for key in keys:
        y = np.array([abs(r[key]) * scale for r in rows])
        ls, _ = _STYLE[key]
        ax.plot(xs, np.where(y > 0, y, np.nan), ls=ls, color=colour, marker="o", ms=2.5,
                label=label if key.endswith("rep") else None)


def gap_frequency_sweep(gf):
    """Figure 'D': largest |F| and |w(0)| against D / R, one colour per frequency."""
    table, freqs, gaps = gf["_table"], gf["_freqs"], gf["_gaps"]
    fig, axs = _fig(1, 2, 4.6, 3.8)
    x = np.asarray(gaps) / 10e-6
    for i, f in enumerate(freqs):
        rows = [table[f, d] for d in gaps]
        _extreme_lines(axs[0, 0], x, rows, f"C{i}", f"{f:g} Hz")
        _extreme_lines(axs[0, 1], x, rows, f"C{i}", f"{f:g} Hz", 1e9, ("w_rep", "w_att"))
    axs[0, 0].set(title="(a) force", ylabel="$|F|$ [N]")
    axs[0, 1].set(title="(b) axis deflection", ylabel="$|w(0)|$ [nm]")
    for ax in axs.flat:
        ax.set(xscale="log", yscale="log", xlabel=r"$\mathcal{D} = D / R$ [-]")
        ax.legend(fontsize="x-small", ncol=2)
    fig.suptitle("R = 10 um, h0 = 1 nm, 1 um layer, E = 1 MPa, mu = 0.1 Pa s, no DLVO, 4 cycles from rest;\n"
                 "solid: max repulsive, dashed: max attractive", fontsize="medium")
    return fig


def amplitude_sweep(am):
    """Figure 'F_alpha_highamp': extremes of F and w(0) against alpha = h0 / D at 1 kHz."""
    table, amps = am["_table"], am["_amplitudes"]
    fig, axs = _fig(1, 2, 4.0, 3.4)
    x = np.asarray(amps) / 50e-9
    rows = [table[a] for a in amps]
    _extreme_lines(axs[0, 0], x, rows, "C0", "no DLVO", 1e6, ("F_rep", "F_att", "F_mean"))
    _extreme_lines(axs[0, 1], x, rows, "C0", "no DLVO", 1e9, ("w_rep", "w_att", "w_mean"))
    axs[0, 0].set(title="(a) force", ylabel=r"$|F|$ [$\mu$N]")
    axs[0, 1].set(title="(b) axis deflection", ylabel="$|w(0)|$ [nm]")
    for ax in axs.flat:
        ax.set(xscale="log", yscale="log", xlabel=r"$\alpha = h_0 / D$ [-]")
        ax.xaxis.set_minor_formatter(NullFormatter())  # the log axis spans < 2 decades: minor labels collide
    fig.suptitle("1 kHz, R = 10 um, D = 50 nm, 1 um layer, E = 1 MPa, mu = 0.1 Pa s, 8 cycles from rest;\n"
                 "solid: max repulsive, dashed: max attractive, dotted: |mean|", fontsize="medium")
    return fig


def frequency_dlvo_sweep(fd):
    """Figure 'omga_DLVO': extremes of F and w(0) against the frequency, without and with DLVO."""
    table, freqs = fd["_table"], fd["_freqs"]
    fig, axs = _fig(1, 2, 4.6, 3.8)
    for i, dl in enumerate(("no DLVO", "moderate DLVO", "strong DLVO")):
        have = [f for f in freqs if (dl, f) in table]
        rows = [table[dl, f] for f in have]
        _extreme_lines(axs[0, 0], have, rows, f"C{i}", dl, 1.0, ("F_rep", "F_att", "F_mean"))
        _extreme_lines(axs[0, 1], have, rows, f"C{i}", dl, 1e9, ("w_rep", "w_att", "w_mean"))
    axs[0, 0].set(title="(a) force", ylabel="$|F|$ [N]")
    axs[0, 1].set(title="(b) axis deflection", ylabel="$|w(0)|$ [nm]")
    for ax in axs.flat:
        ax.set(xscale="log", yscale="log", xlabel=r"frequency $\hat\omega = \omega / 2\pi$ [Hz]")
        ax.legend(fontsize="x-small")
    fig.suptitle("R = 10 um, D = 50 nm, h0 = 35 nm, 1 um layer, E = 1 MPa, mu = 0.1 Pa s, 4 cycles from rest;\n"
                 "solid: max repulsive, dashed: max attractive, dotted: |mean|", fontsize="medium")
    return fig


def complex_plane(cp):
    """Figure 'G_zplane': G* / omega in the complex plane, D increasing along each curve; the 1 kHz star."""
    fig, axs = _fig(1, 2, 4.6, 4.0)
    for i, (f, g) in enumerate(cp["_curves"].items()):
        w = 2 * np.pi * f
        x, y = g.G_storage.to_numpy() / w, g.G_loss.to_numpy() / w
        for ax in axs[0]:
            ax.plot(x, y, "o-", ms=2.5, color=f"C{i}", label=f"{f:g} Hz")
            ax.annotate("", xy=(x[-1], y[-1]), xytext=(x[-2], y[-2]),
                        arrowprops={"arrowstyle": "->", "color": f"C{i}"})
    if "_star" in cp:
        w = 2 * np.pi * 1e3
        z = np.array(list(cp["_star"].values())) / w
        for ax in axs[0]:
            ax.plot(z.real, z.imag, "*", color="m", ms=9, label="1 kHz, D = 50 nm, h0 = 1-35 nm")
    axs[0, 0].set(title="(a) linear axes")
    axs[0, 1].set(title="(b) logarithmic axes", xscale="log", yscale="log")
    for ax in axs.flat:
        ax.set(xlabel=r"$G' / \omega$ [N s/m]", ylabel=r"$G'' / \omega$ [N s/m]")
    axs[0, 1].legend(fontsize="x-small")
    fig.suptitle("G* over D = 5-120 nm (arrows: D increasing), R = 10 um, 1 um layer, E = 1 MPa, mu = 0.1 Pa s",
                 fontsize="medium")
    return fig


def nonmonotonic(nm):
    """The paper's non-monotonic features (figures 'F_L', 'F_nu', no DLVO) on finer grids: none is found."""
    ts, ps, xs, nus = nm["_thickness"], nm["_poisson"], nm["_scaled"], nm["_nus"]
    fig, axs = _fig(1, 3, 3.9, 3.4)
    for i, nu in enumerate(ts):
        for key in ("F_rep", "F_att"):
            ls, _ = _STYLE[key]
            axs[0, 0].plot(xs, [ts[nu][s][key] for s in xs], ls=ls, color=f"C{i}", marker="o", ms=2.5,
                           label=f"nu = {nu:g}" if key == "F_rep" else None)
    axs[0, 0].set(xscale="log", yscale="log", xlabel=r"$\mathcal{L} = L / \sqrt{R D}$ [-]", ylabel="$|F|$ [N]",
                  title="(a) 'F_L': no wiggles")
    axs[0, 1].plot(xs, [ts[0.5][s]["F_rep"] / ts[0.45][s]["F_rep"] for s in xs], "o-", ms=2.5)
    axs[0, 1].axhline(1.0, color="0.6", lw=0.8, ls=":")
    axs[0, 1].set(xscale="log", xlabel=r"$\mathcal{L}$ [-]", ylabel="ratio [-]",
                  title="(b) max repulsive F, nu = 0.5 / 0.45")
    for i, lab in enumerate(ps):
        for key in ("F_rep", "F_att"):
            ls, _ = _STYLE[key]
            y = np.array([ps[lab][nu][key] for nu in nus])
            axs[0, 2].plot(nus, y / y[0], ls=ls, color=f"C{i}", marker="o", ms=2.5,
                           label=lab if key == "F_rep" else None)
    axs[0, 2].set(xlabel=r"Poisson ratio $\nu$ [-]", ylabel=r"$|F| / |F|_{\nu = 0}$ [-]",
                  title="(c) 'F_nu': no minimum near 0.5")
    for ax in (axs[0, 0], axs[0, 2]):
        ax.legend(fontsize="x-small")
    fig.suptitle("no DLVO, R = 1 mm, D = 50 nm, h0 = 45 nm, 1 Hz, E = 17.5 MPa; "
                 "solid: max repulsive, dashed: max attractive", fontsize="medium")
    return fig
