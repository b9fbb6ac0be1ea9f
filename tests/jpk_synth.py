"""Write JPK-layout archives (single curve or map) from given arrays, for reader tests.

The layout follows the real files in tests/data (afmformats' JPK test files):
the map layout keeps the channels' encoder and conversions in
``shared-data/header.properties`` (``lcd-info.<k>.``), the single-curve layout
in each segment header (``channel.<name>.``). Data are big-endian int32 with
an encoder scaling chosen per channel so that the round trip is exact to
the quantisation step (stated by :func:`quantum`).
"""
from __future__ import annotations

import zipfile

import numpy as np

K = 0.191          # N/m, as in the PyFMRheo map
SENS = 1.4678505383171551e-08  # m/V
H_MULT = -1.313575867894901e-07  # nominal height per volt [m/V]
H_OFF = 1.5000229875776883e-05   # [m]
ENC_MULT = {"vDeflection": 1e-8, "height": 1e-7, "measuredHeight": 1e-7}  # V per count
ENC_OFF = {"vDeflection": 0.5, "height": 57.0, "measuredHeight": 57.0}


def quantum(channel: str) -> float:
    """One count of ``channel`` in SI units [m]."""
    return ENC_MULT[channel] * (SENS if channel == "vDeflection" else abs(H_MULT))


def _counts(values_si, channel):
    if channel == "vDeflection":
        volts = np.asarray(values_si) / SENS
    else:
        volts = (np.asarray(values_si) - H_OFF) / H_MULT
    return np.round((volts - ENC_OFF[channel]) / ENC_MULT[channel]).astype(">i4")


def _conversions(prefix, channel):
    if channel == "vDeflection":
        lines = [
            "conversion-set.conversions.base=volts", "conversion-set.conversions.default=force",
            "conversion-set.conversions.list=distance force",
            "conversion-set.conversion.volts.defined=false",
            "conversion-set.conversion.distance.defined=true",
            "conversion-set.conversion.distance.base-calibration-slot=volts",
            f"conversion-set.conversion.distance.scaling.multiplier={SENS!r}",
            "conversion-set.conversion.distance.scaling.offset=0.0",
            "conversion-set.conversion.force.defined=true",
            "conversion-set.conversion.force.base-calibration-slot=distance",
            f"conversion-set.conversion.force.scaling.multiplier={K!r}",
            "conversion-set.conversion.force.scaling.offset=0.0",
        ]
    else:
        lines = [
            "conversion-set.conversions.base=volts", "conversion-set.conversions.default=nominal",
            "conversion-set.conversions.list=nominal",
            "conversion-set.conversion.volts.defined=false",
            "conversion-set.conversion.nominal.defined=true",
            "conversion-set.conversion.nominal.base-calibration-slot=volts",
            f"conversion-set.conversion.nominal.scaling.multiplier={H_MULT!r}",
            f"conversion-set.conversion.nominal.scaling.offset={H_OFF!r}",
        ]
    enc = [f"encoder.scaling.multiplier={ENC_MULT[channel]!r}", f"encoder.scaling.offset={ENC_OFF[channel]!r}",
           "encoder.type=signedinteger"]
    return [prefix + line for line in lines], enc


def _settings(prefix, seg):
    out = [f"{prefix}settings.style={seg['style']}", f"{prefix}settings.segment-settings.style={seg['style']}"]
    if seg["style"] == "modulation":
        out += [f"{prefix}settings.segment-settings.frequency={seg['frequency']!r}",
                f"{prefix}settings.segment-settings.amplitude={seg['amplitude']!r}",
                f"{prefix}settings.segment-settings.start-phase=0.0"]
    return out


def write_jpk(path, curves, *, layout="map", grid=None, positions=None):
    """Write ``curves`` (list of lists of segment dicts) as a JPK archive.

    Each segment dict: ``style`` (extend/pause/modulation/retract),
    ``duration`` [s], ``height`` [m] (base height), ``deflection`` [m];
    modulation segments also ``frequency`` [Hz], ``amplitude`` [m].
    ``layout``: ``"map"`` (``.jpk-force-map``) or ``"single"`` (``.jpk-force``, one curve).
    """
    channels = ("height", "vDeflection", "measuredHeight")
    with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED) as zf:
        if layout == "map":
            nx, ny = grid or (len(curves), 1)
            top = ["type=force-scan-map", f"force-scan-map.indexes.max={len(curves) - 1}",
                   f"force-scan-map.position-pattern.grid.ilength={nx}",
                   f"force-scan-map.position-pattern.grid.jlength={ny}",
                   "force-scan-map.position-pattern.grid.xcenter=0.0", "force-scan-map.position-pattern.grid.ycenter=0.0",
                   f"force-scan-map.position-pattern.grid.ulength={1e-6 * nx!r}",
                   f"force-scan-map.position-pattern.grid.vlength={1e-6 * ny!r}"]
            zf.writestr("header.properties", "\n".join(["#synthetic"] + top) + "\n")
            shared = [f"force-segment-header-infos.count={len(curves[0])}", f"lcd-infos.count={len(channels)}"]
            for n, seg in enumerate(curves[0]):
                shared += _settings(f"force-segment-header-info.{n}.", seg)
            for kk, ch in enumerate(channels):
                conv, enc = _conversions(f"lcd-info.{kk}.", "vDeflection" if ch == "vDeflection" else "height")
                shared += [f"lcd-info.{kk}.channel.name={ch}", f"lcd-info.{kk}.type=integer-data"] + conv
                shared += [f"lcd-info.{kk}.{e}" for e in enc]
            zf.writestr("shared-data/header.properties", "\n".join(shared) + "\n")
        else:
            zf.writestr("header.properties", f"force-scan-series.force-segments.count={len(curves[0])}\n")
        for i, segs in enumerate(curves):
            root = f"index/{i}/" if layout == "map" else ""
            if layout == "map":
                x, y = positions[i] if positions else ((i % nx + 0.5) * 1e-6 - 0.5e-6 * nx,
                                                      (i // nx + 0.5) * 1e-6 - 0.5e-6 * ny)
                zf.writestr(root + "header.properties",
                            f"force-scan-series.header.position.x={x!r}\nforce-scan-series.header.position.y={y!r}\n")
            for n, seg in enumerate(segs):
                base = f"{root}segments/{n}/"
                npts = len(seg["deflection"])
                hdr = [f"force-segment-header.num-points={npts}", f"force-segment-header.duration={seg['duration']!r}",
                       "channels.list=" + " ".join(channels)]
                if layout != "map":
                    hdr += _settings("force-segment-header.", seg)
                for kk, ch in enumerate(channels):
                    hdr.append(f"channel.{ch}.data.file.name=channels/{ch}.dat")
                    hdr.append(f"channel.{ch}.data.file.format=raw")
                    values = seg["deflection"] if ch == "vDeflection" else seg["height"]
                    zf.writestr(base + f"channels/{ch}.dat", _counts(values, ch).tobytes())
                    if layout == "map":
                        hdr.append(f"channel.{ch}.lcd-info.*={kk}")
                    else:
                        conv, enc = _conversions(f"channel.{ch}.", "vDeflection" if ch == "vDeflection" else "height")
                        hdr += conv + [f"channel.{ch}.data.{e}" for e in enc] + [f"channel.{ch}.data.type=integer"]
                zf.writestr(base + "segment-header.properties", "\n".join(hdr) + "\n")


def curve_segments(curve):
    """A ForceCurve with modulation segments (e.g. from synthetic_curve) as write_jpk segment dicts."""
    from afm_ehd.io.jpk_modulation import modulation_segments

    sl = curve.segment_slices()
    t, z, d = curve["time"], curve["base_height"], curve["deflection"]

    def seg(style, s, **kw):
        n = s.stop - s.start
        dur = (t[s.stop - 1] - t[s.start]) * n / (n - 1)
        return {"style": style, "duration": float(dur), "height": z[s], "deflection": d[s], **kw}

    out = [seg("extend", sl["approach"])]
    if "dwell" in sl:
        out.append(seg("pause", sl["dwell"]))
    for m in modulation_segments(curve):
        out.append(seg("modulation", m.samples, frequency=m.frequency, amplitude=m.amplitude))
    out.append(seg("retract", sl["retract"]))
    return out


def tile_jpk_map(source, dest, n_curves: int, *, nx: int | None = None) -> None:
    """A bigger JPK map or QI file made of ``source``'s curves repeated (curve ``i`` is a copy of source curve
    ``i % n``) on an ``nx`` x ``ceil(n_curves / nx)`` grid (default: near-square), for reader and memory tests.

    The map header's grid shape and every curve's position and position index are rewritten to the new grid (the
    grid's centre and size are kept); everything else, the data channels included, is copied byte for byte, so
    afmformats reads the result as it reads ``source``.
    """
    import math
    import re

    with zipfile.ZipFile(source) as src:
        names = src.namelist()
        curves = sorted({int(m.group(1)) for m in map(re.compile(r"^index/(\d+)/").match, names) if m})
        top = src.read("header.properties").decode("latin-1")
        kind = re.search(r"^type=(\S+)$", top, re.M).group(1)
        nx = nx or math.ceil(math.sqrt(n_curves))
        ny = math.ceil(n_curves / nx)

        def grid(key):
            return float(re.search(rf"^{kind}\.position-pattern\.grid\.{key}=(\S+)$", top, re.M).group(1))

        xc, yc, ul, vl = grid("xcenter"), grid("ycenter"), grid("ulength"), grid("vlength")
        for key, value in (("ilength", nx), ("jlength", ny)):
            top = re.sub(rf"^({kind}\.position-pattern\.grid\.{key})=\S+$", rf"\g<1>={value}", top, flags=re.M)
        top = re.sub(rf"^({kind}\.indexes\.max)=\S+$", rf"\g<1>={n_curves - 1}", top, flags=re.M)
        with zipfile.ZipFile(dest, "w", zipfile.ZIP_DEFLATED) as out:
            for name in names:
                if not name.startswith("index/"):
                    out.writestr(src.getinfo(name), top if name == "header.properties" else src.read(name),
                                 compress_type=zipfile.ZIP_DEFLATED)
            out.writestr("index/", b"")
            members = {j: [n for n in names if n.startswith(f"index/{j}/")] for j in curves}
            cache = {n: src.read(n) for j in curves for n in members[j]}
            for i in range(n_curves):
                j = curves[i % len(curves)]
                ix, iy = i % nx, i // nx
                x, y = xc - ul / 2 + (ix + 0.5) * ul / nx, yc - vl / 2 + (iy + 0.5) * vl / ny
                for name in members[j]:
                    data = cache[name]
                    if name == f"index/{j}/header.properties":
                        text = data.decode("latin-1")
                        text = re.sub(r"^(\S+\.header\.position\.x)=\S+$", rf"\g<1>={x!r}", text, flags=re.M)
                        text = re.sub(r"^(\S+\.header\.position\.y)=\S+$", rf"\g<1>={y!r}", text, flags=re.M)
                        text = re.sub(r"^(\S+\.header\.position-index)=\S+$", rf"\g<1>={i}", text, flags=re.M)
                        data = text.encode("latin-1")
                    out.writestr(f"index/{i}/" + name[len(f"index/{j}/"):], data, compress_type=zipfile.ZIP_DEFLATED)
