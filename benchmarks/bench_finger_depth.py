"""How much of each labelled pointing finger the D435 sees in depth, and what that does to the
manual 3D finger ray (the evidence behind "hand_geometry to the finger ray: not measurable").

    python benchmarks/bench_finger_depth.py [--data ../shared/data/realsense-two-people-pointing]
                                            [--labels benchmarks/labels/realsense-two-people-pointing]

For every labelled pointing arm with a visible finger (ambiguous labels left out) it samples the
depth image along the labelled line index MCP -> tip (one sample per pixel of length) and prints:

- ``valid``: the share of the line's pixels with any depth reading;
- ``layer``: the share that lies in the hand's depth layer (within 6 cm of the MCP's depth,
  the nearest layer of its patch within 20 cm of the lifted wrist), and ``last``: the furthest
  position along the finger (0 = MCP, 1 = tip) that still does; beyond it the pixels read the
  wall or a blend of finger and wall;
- ``span``: the length (cm) of finger over which the manual ray's depth slope is fitted
  (:func:`deixis.evaluation.real.manual_rays`: the 3-pixel band, the first 80%, the hand layer);
- ``sigma``: the 1-sigma uncertainty of the finger's out-of-image angle from that fit's
  residuals (one independent sample per position along the finger; the stereo matcher's window
  is wider than the 3-5 px finger, so neighbouring pixels are not independent and this is a
  lower bound);
- ``dz``: the sign of the finger ray's and the arm ray's camera-frame z (``-`` toward the
  camera, ``+`` away, ``0`` no slope could be fitted), and the angle between them.

Nothing here is tuned: it reads the labels and the depth.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "src"))

from deixis.evaluation.real import angle_deg, finger_line, load_labels, manual_rays  # noqa: E402
from deixis.io.cameras import load_camera  # noqa: E402
from deixis.io.images import read_depth  # noqa: E402

BAND_M = 0.06  # the hand layer: as manual_rays


def finger_coverage(kp: dict, wrist: np.ndarray | None, depth_z: np.ndarray, fx: float) -> dict | None:
    """The coverage figures of one labelled finger (see the module docstring), or None when the
    MCP has no depth layer near the wrist."""
    (u0, v0), (u1, v1) = kp["index_mcp"], kp["index_tip"]
    line = finger_line(kp, wrist, depth_z)
    if line is None:
        return None
    z_mcp, ts, us, vs = line
    length_px = math.hypot(u1 - u0, v1 - v0)
    h, w = depth_z.shape

    def along(du: int, dv: int) -> np.ndarray:
        return depth_z[np.clip(np.round(vs + dv).astype(int), 0, h - 1),
                       np.clip(np.round(us + du).astype(int), 0, w - 1)].astype(np.float64)

    z = along(0, 0)
    in_layer = (z > 0) & (np.abs(z - z_mcp) < BAND_M)
    band = [(ts, zz) for du in (-1, 0, 1) for dv in (-1, 0, 1) for zz in [along(du, dv)]]
    t = np.concatenate([tt[(zz > 0) & (np.abs(zz - z_mcp) < BAND_M) & (tt <= 0.8)] for tt, zz in band])
    zs = np.concatenate([zz[(zz > 0) & (np.abs(zz - z_mcp) < BAND_M) & (tt <= 0.8)] for tt, zz in band])
    length_m = length_px * z_mcp / fx
    sigma = math.nan
    uniq = np.unique(t)
    if uniq.size > 2:
        a = np.vstack([t, np.ones_like(t)]).T
        sol = np.linalg.lstsq(a, zs, rcond=None)[0]
        r = zs - a @ sol
        s2 = float(r @ r) / max(t.size - 2, 1)
        se = math.sqrt(s2 / float(np.sum((uniq - uniq.mean()) ** 2)))  # one sample per position
        sigma = math.degrees(math.atan(se / length_m))
    return {"length_px": length_px, "length_cm": 100 * length_m, "z_mcp": z_mcp,
            "valid": float((z > 0).mean()), "layer": float(in_layer.mean()),
            "last": float(ts[in_layer].max()) if in_layer.any() else 0.0,
            "span_cm": 100 * length_m * float(np.ptp(t)) if t.size else 0.0, "sigma_deg": sigma}


def _sign(dz: float) -> str:
    return "0" if abs(dz) < 1e-6 else ("-" if dz < 0 else "+")


def main(argv: list[str] | None = None) -> list[dict]:
    base = Path(os.environ.get("DEIXIS_SAMPLE_DATA", ROOT.parent / "shared" / "data"))
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--data", type=Path, default=base / "realsense-two-people-pointing")
    ap.add_argument("--labels", type=Path, default=ROOT / "benchmarks" / "labels" / "realsense-two-people-pointing")
    args = ap.parse_args(argv)
    if not (args.data / "depth").is_dir():
        sys.exit(f"no recording at {args.data} (set DEIXIS_SAMPLE_DATA or --data)")
    cam = load_camera(args.data / "camera.json")
    rows: list[dict] = []
    print("| frame | person | arm | finger px / cm | MCP z m | valid | layer | last | span cm | sigma | "
          "dz finger / arm | finger to arm |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|")
    for name, labs in sorted(load_labels(args.labels).items()):
        depth = read_depth(args.data / "depth" / f"{name}.png", cam.depth_scale)
        for lab in labs:
            if not lab.pointing or lab.ambiguous or not lab.finger_visible:
                continue
            manual = manual_rays(lab, depth, cam)
            for arm in lab.arms:
                kp = lab.keypoints_px.get(arm, {})
                if "index_mcp" not in kp or "index_tip" not in kp:
                    continue
                c = finger_coverage(kp, manual[arm]["joints"].get(f"{arm}_wrist"), depth, cam.intrinsics.fx)
                fr, ar = manual[arm]["finger"], manual[arm]["arm"]
                row = {"frame": name, "person": lab.person, "arm": arm, **(c or {}),
                       "finger_dz": fr[1][2] if fr else None, "arm_dz": ar[1][2] if ar else None,
                       "finger_to_arm_deg": angle_deg(fr[1], ar[1]) if fr and ar else None}
                rows.append(row)
                if c is None:
                    print(f"| {name} | {lab.person} | {arm} | - | no depth layer at the MCP near the wrist "
                          f"| | | | | | | |")
                    continue
                dz = f"{_sign(row['finger_dz']) if fr else '-'} / {_sign(row['arm_dz']) if ar else '-'}"
                fa = f"{row['finger_to_arm_deg']:.0f}°" if row["finger_to_arm_deg"] is not None else "-"
                print(f"| {name} | {lab.person} | {arm} | {c['length_px']:.0f} / {c['length_cm']:.1f} | "
                      f"{c['z_mcp']:.2f} | {c['valid']:.2f} | {c['layer']:.2f} | {c['last']:.2f} | "
                      f"{c['span_cm']:.1f} | {c['sigma_deg']:.0f}° | {dz} | {fa} |")
    _summary(rows)
    return rows


def _summary(rows: list[dict]) -> None:
    seen = [r for r in rows if "layer" in r]

    def mp(key: str) -> str:
        v = np.array([r[key] for r in seen if r.get(key) is not None and np.isfinite(r[key])], float)
        return f"{np.median(v):.2f} / {np.percentile(v, 90):.2f} (n={v.size})" if v.size else "-"

    print(f"\n{len(rows)} labelled pointing fingers; {len(rows) - len(seen)} with no depth layer at the MCP")
    for key, what in (("length_cm", "finger length, cm"), ("valid", "share of the line with depth"),
                      ("layer", "share in the hand's layer"), ("last", "last in-layer position"),
                      ("span_cm", "fitted span, cm"), ("sigma_deg", "out-of-image sigma, deg"),
                      ("finger_to_arm_deg", "manual finger ray to manual arm ray, deg")):
        print(f"{what} (median / p90): {mp(key)}")
    fz = [r["finger_dz"] for r in rows if r.get("finger_dz") is not None]
    az = [r["arm_dz"] for r in rows if r.get("arm_dz") is not None]
    print(f"manual finger rays away from the camera: {sum(z > 1e-6 for z in fz)}, toward: "
          f"{sum(z < -1e-6 for z in fz)}, no slope: {sum(abs(z) <= 1e-6 for z in fz)} (of {len(fz)}); "
          f"manual arm rays toward the camera: {sum(z < 0 for z in az)} of {len(az)}")


if __name__ == "__main__":
    main()
