#!/usr/bin/env python3
"""Pinocchio oracle for `tauforge eval`.

For every robot: draw seeded random samples (q, v, a), run
`tauforge eval URDF [--fixed-base] --input FILE --frames A,B,...`, compute the
same quantities with Pinocchio, and compare them. Exit status 1 on any failure.

    python oracle.py                         # all robots, 20 samples each
    python oracle.py --robot solo12 --samples 5 --keep
    python oracle.py --self-check            # no tauforge needed: see below

--self-check replaces tauforge by `oracle.py fake-eval`, a stand-in with the
same command line and output format. It is built on Pinocchio but computes
every quantity by a different route than the oracle (mass matrix as a sum of
J^T I J over bodies, tau = M a + h, CoM / centroidal map as sums over bodies,
frame placements and jacobians from the parent joint's) and it reads the
tauforge-format q directly, on a copy of the URDF whose continuous joints are
turned into plain revolute ones. So a pass checks the comparison code, the
continuous-joint q mapping, the JSON plumbing, and that a perturbation of each
quantity is caught.
"""

from __future__ import annotations

import argparse
import importlib.metadata
import json
import math
import os
import shutil
import subprocess
import sys
import tempfile
import xml.etree.ElementTree as ET
import zlib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pinocchio as pin

HERE = Path(__file__).resolve().parent
REPO = HERE.parent.parent
TOL = 1e-10
SEED = 20240611
DEFAULT_SAMPLES = 20
EXPECTED_VERSIONS = {"pin": "4.1.0", "example-robot-data": "5.0.0"}

# Quantities compared per sample; frames add f.pos / f.rot / f.J.
QUANTITIES = ["tau", "nle", "gravity", "com", "mass_matrix",
              "centroidal_momentum_matrix"]
FRAME_QUANTITIES = [("translation", "f.pos"), ("rotation", "f.rot"),
                    ("jacobian", "f.J")]
SHORT = {"tau": "tau", "nle": "nle", "gravity": "grav", "com": "com",
         "mass_matrix": "M", "centroidal_momentum_matrix": "Ag"}
COLUMNS = [SHORT[k] for k in QUANTITIES] + [s for _, s in FRAME_QUANTITIES]


# --------------------------------------------------------------------------
# Robots
# --------------------------------------------------------------------------

@dataclass
class Robot:
    name: str
    source: str          # "erd" (example-robot-data) or "repo"
    rel: str             # path under the ERD robots dir or under the repo root
    floating: bool
    frames: list[str]
    note: str = ""

    def urdf(self) -> Path:
        if self.source == "erd":
            return erd_robots_dir() / self.rel
        return REPO / self.rel


ROBOTS = [
    Robot("talos_reduced", "erd", "talos_data/robots/talos_reduced.urdf", True,
          ["left_sole_link", "right_sole_link",
           "wrist_left_ft_tool_link", "wrist_right_ft_tool_link"]),
    Robot("talos_full_v2", "erd", "talos_data/robots/talos_full_v2.urdf", True,
          ["left_sole_link", "right_sole_link",
           "gripper_left_fingertip_1_link", "gripper_right_fingertip_3_link"],
          note="mimic joints are independent DOFs (Pinocchio mimic=False)"),
    Robot("hyq_no_sensors", "erd", "hyq_description/robots/hyq_no_sensors.urdf",
          True, ["lf_foot", "rf_foot", "lh_foot", "rh_foot"]),
    Robot("solo12", "erd", "solo_description/robots/solo12.urdf", True,
          ["FL_FOOT", "FR_FOOT", "HL_FOOT", "HR_FOOT"]),
    Robot("ur5_robot", "erd", "ur_description/urdf/ur5_robot.urdf", False,
          ["tool0", "ee_link"]),
    Robot("double_pendulum", "erd",
          "double_pendulum_description/urdf/double_pendulum.urdf", False,
          ["link2"]),
    # Same pendulum with `continuous` joints: exercises the cos/sin q mapping.
    Robot("double_pendulum_continuous", "erd",
          "double_pendulum_description/urdf/double_pendulum_continuous.urdf",
          False, ["link2"]),
    Robot("alexander_v1.lowerBodyOnly", "erd",
          "alexander_description/urdf/alexander_v1.lowerBodyOnly.urdf", True,
          ["LEFT_FOOT", "RIGHT_FOOT"]),
    Robot("simple_humanoid", "erd",
          "simple_humanoid_description/urdf/simple_humanoid.urdf", True,
          ["l_ankle", "r_ankle"]),
    Robot("humanoid38", "repo", "examples/robots/humanoid38.urdf", True,
          ["l_sole", "r_sole", "l_sole_fl"]),
    Robot("lower_body16", "repo", "examples/robots/lower_body16.urdf", True,
          ["l_sole", "r_sole", "l_sole_fl"]),
]
ROBOTS_BY_NAME = {r.name: r for r in ROBOTS}


def erd_robots_dir() -> Path:
    """The robots/ dir of the installed example-robot-data (a cmeel wheel:
    no Python module, the data lives under site-packages/cmeel.prefix)."""
    rel = "cmeel.prefix/share/example-robot-data/robots"
    try:
        p = Path(importlib.metadata.distribution("example-robot-data")
                 .locate_file(rel))
        if p.is_dir():
            return p
    except importlib.metadata.PackageNotFoundError:
        pass
    # Fallback: pinocchio lives in cmeel.prefix/lib/pythonX.Y/site-packages.
    p = Path(pin.__file__).resolve().parents[4] / "share/example-robot-data/robots"
    if p.is_dir():
        return p
    sys.exit("oracle: example-robot-data is not installed "
             "(pip install example-robot-data==5.0.0)")


def build_model(urdf: Path | str, floating: bool) -> pin.Model:
    # Not example_robot_data's loaders: those add rotor inertia from the SRDF.
    if floating:
        return pin.buildModelFromUrdf(str(urdf), pin.JointModelFreeFlyer())
    return pin.buildModelFromUrdf(str(urdf))


def first_movable(floating: bool) -> int:
    """Index in m.names of the first movable (non-root) joint."""
    return 2 if floating else 1


def frame_id(m: pin.Model, name: str) -> int:
    for ftype in (pin.BODY, pin.FIXED_JOINT, pin.JOINT, pin.OP_FRAME):
        if m.existFrame(name, ftype):
            return m.getFrameId(name, ftype)
    raise KeyError(name)


# --------------------------------------------------------------------------
# q layout: tauforge q = Pinocchio q with each continuous joint's (cos, sin)
# replaced by the angle, joints in the same order.
# --------------------------------------------------------------------------

@dataclass
class JointSlot:
    name: str
    kind: str        # "free", "continuous", "scalar"
    pin_idx: int     # idx_q in Pinocchio q
    tf_idx: int      # index in tauforge q
    lower: float = -math.pi
    upper: float = math.pi


@dataclass
class Layout:
    slots: list[JointSlot] = field(default_factory=list)
    nq_pin: int = 0
    nq_tf: int = 0
    nv: int = 0

    def to_pin(self, q_tf: np.ndarray) -> np.ndarray:
        q = np.zeros(self.nq_pin)
        for s in self.slots:
            if s.kind == "free":
                q[s.pin_idx:s.pin_idx + 7] = q_tf[s.tf_idx:s.tf_idx + 7]
            elif s.kind == "continuous":
                th = q_tf[s.tf_idx]
                q[s.pin_idx] = math.cos(th)
                q[s.pin_idx + 1] = math.sin(th)
            else:
                q[s.pin_idx] = q_tf[s.tf_idx]
        return q

    @property
    def n_continuous(self) -> int:
        return sum(s.kind == "continuous" for s in self.slots)


def make_layout(m: pin.Model) -> Layout:
    lay = Layout(nq_pin=m.nq, nv=m.nv)
    tf = 0
    for i in range(1, m.njoints):
        j = m.joints[i]
        short = j.shortname()
        if j.nq == 7 and j.nv == 6:
            kind, width = "free", 7
        elif j.nq == 2 and j.nv == 1:
            assert "Unbounded" in short or "RUB" in short, short
            kind, width = "continuous", 1
        elif j.nq == 1 and j.nv == 1:
            kind, width = "scalar", 1
        else:
            raise ValueError(f"joint {m.names[i]}: unsupported Pinocchio joint "
                             f"type {short} (nq={j.nq}, nv={j.nv})")
        s = JointSlot(m.names[i], kind, j.idx_q, tf)
        if kind == "scalar":
            lo = float(m.lowerPositionLimit[j.idx_q])
            hi = float(m.upperPositionLimit[j.idx_q])
            if math.isfinite(lo) and math.isfinite(hi) and lo < hi:
                s.lower, s.upper = lo, hi
        lay.slots.append(s)
        tf += width
    lay.nq_tf = tf
    return lay


def make_samples(lay: Layout, n: int, seed: int) -> list[dict]:
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(n):
        q = np.zeros(lay.nq_tf)
        for s in lay.slots:
            if s.kind == "free":
                q[s.tf_idx:s.tf_idx + 3] = rng.uniform(-1.0, 1.0, 3)
                quat = rng.normal(size=4)          # x, y, z, w (Pinocchio order)
                q[s.tf_idx + 3:s.tf_idx + 7] = quat / np.linalg.norm(quat)
            else:
                q[s.tf_idx] = rng.uniform(s.lower, s.upper)
        v = rng.normal(size=lay.nv)
        a = rng.normal(size=lay.nv)
        out.append({"q": q.tolist(), "v": v.tolist(), "a": a.tolist()})
    return out


# --------------------------------------------------------------------------
# Pinocchio reference
# --------------------------------------------------------------------------

def skew(r: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -r[2], r[1]], [r[2], 0.0, -r[0]], [-r[1], r[0], 0.0]])


def pinocchio_reference(m: pin.Model, lay: Layout, samples: list[dict],
                        fids: dict[str, int]) -> list[dict]:
    """Per sample, the quantities of `tauforge eval`, computed with
    Pinocchio's own algorithms. Fixed base: mass/com/Ag leave out the root
    link's inertia (m.inertias[0]), as Pinocchio does; `with_root` holds the
    com / Ag that include it (see compare_robot)."""
    d = m.createData()
    m0 = m.inertias[0].mass
    c0 = np.array(m.inertias[0].lever)
    mass = pin.computeTotalMass(m)
    refs = []
    for s in samples:
        q = lay.to_pin(np.array(s["q"]))
        v = np.array(s["v"])
        a = np.array(s["a"])
        r = {}
        r["tau"] = pin.rnea(m, d, q, v, a).copy()
        r["nle"] = pin.nonLinearEffects(m, d, q, v).copy()
        r["gravity"] = pin.computeGeneralizedGravity(m, d, q).copy()
        r["com"] = np.array(pin.centerOfMass(m, d, q)).copy()
        M = np.array(pin.crba(m, d, q)).copy()
        r["mass_matrix"] = np.triu(M) + np.triu(M, 1).T   # crba fills the upper triangle
        Ag = np.array(pin.computeCentroidalMap(m, d, q)).copy()   # rows [lin; ang]
        r["centroidal_momentum_matrix"] = Ag
        pin.computeJointJacobians(m, d, q)
        pin.framesForwardKinematics(m, d, q)
        frames = {}
        for name, fid in fids.items():
            oMf = d.oMf[fid]
            frames[name] = {
                "translation": np.array(oMf.translation).copy(),
                "rotation": np.array(oMf.rotation).copy(),
                "jacobian": np.array(pin.getFrameJacobian(m, d, fid, pin.LOCAL)).copy(),
            }
        r["frames"] = frames
        if m0 > 0.0:
            # The same with the (static) root link's inertia included.
            G = r["com"]
            Gr = (mass * G + m0 * c0) / (mass + m0)
            Agr = Ag.copy()
            Agr[3:6] += skew(G - Gr) @ Ag[0:3]     # L_G' = L_G + (G - G') x p
            r["with_root"] = {"com": Gr, "centroidal_momentum_matrix": Agr}
        refs.append(r)
    return refs


# --------------------------------------------------------------------------
# Comparison
# --------------------------------------------------------------------------

def rel_err(got, ref) -> tuple[float, str]:
    """max |got - ref| / max(1, ||ref||); inf (with a reason) on a shape
    mismatch or a non-finite value."""
    ref = np.asarray(ref, dtype=float)
    try:
        g = np.asarray(got, dtype=float)
    except (TypeError, ValueError):
        return math.inf, "not a numeric array"
    if g.shape != ref.shape:
        return math.inf, f"shape {list(g.shape)}, expected {list(ref.shape)}"
    if not np.all(np.isfinite(g)):
        return math.inf, "non-finite value"
    scale = max(1.0, float(np.linalg.norm(ref)))
    return float(np.max(np.abs(g - ref), initial=0.0)) / scale, ""


@dataclass
class Result:
    robot: str
    nq: int = 0
    nv: int = 0
    errs: dict = field(default_factory=dict)   # column -> worst rel err
    problems: list[str] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)
    skipped: str = ""

    @property
    def ok(self) -> bool:
        return not self.skipped and not self.problems and all(
            e <= TOL for e in self.errs.values())


def compare_robot(res: Result, m: pin.Model, lay: Layout, floating: bool,
                  refs: list[dict], out: dict, frames: list[str]) -> None:
    names = list(m.names)[first_movable(floating):]
    got_names = out.get("joint_names")
    if got_names != names:
        if not isinstance(got_names, list):
            res.problems.append(f"joint_names missing or not a list: {got_names!r}")
        else:
            k = next((i for i, (x, y) in enumerate(zip(got_names, names)) if x != y),
                     min(len(got_names), len(names)))
            res.problems.append(
                f"joint_names differ at index {k}: tauforge "
                f"{got_names[k:k + 3]} vs pinocchio {names[k:k + 3]} "
                f"(lengths {len(got_names)} vs {len(names)})")
    if out.get("nq") != lay.nq_tf:
        res.problems.append(f"nq: tauforge {out.get('nq')}, expected {lay.nq_tf} "
                            f"(pinocchio nq {m.nq} - {lay.n_continuous} continuous)")
    if out.get("nv") != m.nv:
        res.problems.append(f"nv: tauforge {out.get('nv')}, expected {m.nv}")

    # Mass. Fixed base: Pinocchio's total leaves out the root link (it is
    # welded to the universe). Accept either convention, and compare com/Ag
    # with the matching one.
    mass = pin.computeTotalMass(m)
    m0 = m.inertias[0].mass
    with_root = False
    got_mass = out.get("mass")
    if not isinstance(got_mass, (int, float)):
        res.problems.append(f"mass missing or not a number: {got_mass!r}")
    elif abs(got_mass - mass) <= TOL * max(1.0, mass):
        if m0 > 0:
            res.notes.append(f"mass {got_mass:.6g} excludes root link ({m0:.6g} kg), as Pinocchio")
    elif m0 > 0 and abs(got_mass - (mass + m0)) <= TOL * max(1.0, mass + m0):
        with_root = True
        res.notes.append(f"mass {got_mass:.6g} includes root link ({m0:.6g} kg); "
                         "com/Ag compared with the root link included")
    else:
        extra = f" or {mass + m0!r} with root link" if m0 > 0 else ""
        res.problems.append(f"mass: tauforge {got_mass!r}, pinocchio {mass!r}{extra}")

    got_samples = out.get("samples")
    if not isinstance(got_samples, list) or len(got_samples) != len(refs):
        res.problems.append(
            f"samples: expected a list of {len(refs)}, got "
            f"{len(got_samples) if isinstance(got_samples, list) else type(got_samples).__name__}")
        got_samples = []

    worst = {c: 0.0 for c in COLUMNS}
    where = {}
    for k, (ref, got) in enumerate(zip(refs, got_samples)):
        if not isinstance(got, dict):
            res.problems.append(f"sample {k}: not an object")
            continue
        for key in QUANTITIES:
            r = ref[key]
            if with_root and key in ref.get("with_root", {}):
                r = ref["with_root"][key]
            if key not in got:
                e, why = math.inf, "missing"
            else:
                e, why = rel_err(got[key], r)
            col = SHORT[key]
            if why and not any(p.startswith(f"{col}:") for p in res.problems):
                res.problems.append(f"{col}: sample {k}: {why}")
            if e > worst[col]:
                worst[col], where[col] = e, f"sample {k}"
        gf = got.get("frames")
        for fname in frames:
            fr = gf.get(fname) if isinstance(gf, dict) else None
            for fkey, col in FRAME_QUANTITIES:
                if fr is None or fkey not in fr:
                    e, why = math.inf, f"frame {fname}: {fkey} missing"
                else:
                    e, why = rel_err(fr[fkey], ref["frames"][fname][fkey])
                    why = f"frame {fname}: {why}" if why else ""
                if why and not any(p.startswith(f"{col}:") for p in res.problems):
                    res.problems.append(f"{col}: sample {k}: {why}")
                if e > worst[col]:
                    worst[col], where[col] = e, f"sample {k}, frame {fname}"
    res.errs = worst
    for col, e in worst.items():
        if e > TOL and math.isfinite(e):
            res.problems.append(f"{col}: rel err {e:.3e} > {TOL:g} at {where[col]}")


# --------------------------------------------------------------------------
# Running tauforge
# --------------------------------------------------------------------------

def run_eval(cmd: list[str], urdf: Path, floating: bool, samples: list[dict],
             frames: list[str], workdir: Path, tag: str) -> dict:
    inp = workdir / f"{tag}.input.json"
    inp.write_text(json.dumps({"samples": samples}))
    argv = list(cmd) + ["eval", str(urdf)]
    if not floating:
        argv.append("--fixed-base")
    argv += ["--input", str(inp), "--frames", ",".join(frames)]
    try:
        p = subprocess.run(argv, capture_output=True, text=True, timeout=600)
    except FileNotFoundError as e:
        raise RuntimeError(f"cannot run {argv[0]}: {e}") from None
    except subprocess.TimeoutExpired:
        raise RuntimeError(f"timed out: {' '.join(argv)}") from None
    (workdir / f"{tag}.output.json").write_text(p.stdout)
    if p.returncode != 0:
        raise RuntimeError(f"exit status {p.returncode}: {' '.join(argv)}\n"
                           + p.stderr.strip()[-3000:])
    try:
        return json.loads(p.stdout)
    except json.JSONDecodeError as e:
        raise RuntimeError(f"stdout is not JSON ({e}); first 300 chars: "
                           f"{p.stdout[:300]!r}\nstderr: {p.stderr.strip()[-1000:]}") from None


def check_robot(robot: Robot, cmd: list[str], nsamples: int, workdir: Path,
                fake_flags: list[str] | None = None) -> Result:
    res = Result(robot.name)
    urdf = robot.urdf()
    if not urdf.is_file():
        if robot.source == "repo":
            res.skipped = f"{urdf} does not exist (yet)"
            return res
        res.problems.append(f"URDF not found: {urdf}")
        return res
    try:
        m = build_model(urdf, robot.floating)
        lay = make_layout(m)
    except Exception as e:  # noqa: BLE001 - report, don't crash the table
        res.problems.append(f"pinocchio cannot load the model: {e}")
        return res
    res.nq, res.nv = lay.nq_tf, m.nv
    if lay.n_continuous:
        res.notes.append(f"{lay.n_continuous} continuous joint(s): pinocchio nq {m.nq}")
    if robot.note:
        res.notes.append(robot.note)
    fids = {}
    for f in robot.frames:
        try:
            fids[f] = frame_id(m, f)
        except KeyError:
            res.problems.append(f"frame {f!r} is not in the Pinocchio model")
    if res.problems:
        return res
    seed = SEED + zlib.crc32(robot.name.encode())
    samples = make_samples(lay, nsamples, seed)
    refs = pinocchio_reference(m, lay, samples, fids)
    try:
        out = run_eval(list(cmd) + (fake_flags or []), urdf, robot.floating,
                       samples, robot.frames, workdir, robot.name)
    except RuntimeError as e:
        res.problems.append(f"tauforge eval failed: {e}")
        return res
    if not isinstance(out, dict):
        res.problems.append("tauforge output is not a JSON object")
        return res
    compare_robot(res, m, lay, robot.floating, refs, out, robot.frames)
    return res


# --------------------------------------------------------------------------
# Self-check stand-in: `oracle.py fake-eval URDF [--fixed-base] --input F
# --frames A,B [--include-root-inertia] [--perturb KEY]`
# --------------------------------------------------------------------------

def revolute_copy(urdf: Path, dst: Path) -> Path:
    """Copy of the URDF with continuous joints made revolute, so Pinocchio's
    q for them is the angle itself (limits don't matter to the dynamics)."""
    tree = ET.parse(urdf)
    for j in tree.getroot().iter("joint"):
        if j.get("type") == "continuous":
            j.set("type", "revolute")
            lim = j.find("limit")
            if lim is None:
                lim = ET.SubElement(j, "limit")
            lim.set("lower", "-1e3")
            lim.set("upper", "1e3")
            lim.set("effort", lim.get("effort", "0"))
            lim.set("velocity", lim.get("velocity", "0"))
    tree.write(dst)
    return dst


def fake_eval(argv: list[str]) -> int:
    ap = argparse.ArgumentParser(prog="oracle.py fake-eval")
    ap.add_argument("urdf")
    ap.add_argument("--fixed-base", action="store_true")
    ap.add_argument("--input", required=True)
    ap.add_argument("--frames", default="")
    ap.add_argument("--include-root-inertia", action="store_true")
    ap.add_argument("--perturb", default="")
    a = ap.parse_args(argv)
    floating = not a.fixed_base
    with tempfile.TemporaryDirectory() as td:
        m = build_model(revolute_copy(Path(a.urdf), Path(td) / "rev.urdf"), floating)
    assert all(j.nq == j.nv or j.nq == 7 for j in m.joints[1:])
    d = m.createData()
    frames = [f for f in a.frames.split(",") if f]
    fids = {f: frame_id(m, f) for f in frames}
    first = 0 if a.include_root_inertia else 1
    bodies = range(first, m.njoints)
    total = sum(m.inertias[i].mass for i in bodies)
    out = {"joint_names": list(m.names)[first_movable(floating):],
           "nq": m.nq, "nv": m.nv, "mass": total, "samples": []}
    for s in json.loads(Path(a.input).read_text())["samples"]:
        q, v, acc = np.array(s["q"]), np.array(s["v"]), np.array(s["a"])
        pin.computeJointJacobians(m, d, q)         # also forward kinematics
        Jl = [np.zeros((6, m.nv))] + [pin.getJointJacobian(m, d, i, pin.LOCAL)
                                      for i in range(1, m.njoints)]
        Jw = [np.zeros((6, m.nv))] + [pin.getJointJacobian(m, d, i, pin.WORLD)
                                      for i in range(1, m.njoints)]
        M = sum(Jl[i].T @ m.inertias[i].matrix() @ Jl[i] for i in range(1, m.njoints))
        h = pin.rnea(m, d, q, v, np.zeros(m.nv)).copy()
        g = pin.rnea(m, d, q, np.zeros(m.nv), np.zeros(m.nv)).copy()
        # CoM and centroidal map as sums over bodies (world frame).
        com = sum(m.inertias[i].mass * d.oMi[i].act(m.inertias[i].lever)
                  for i in bodies) / total
        h0 = sum(d.oMi[i].act(m.inertias[i]).matrix() @ Jw[i] for i in bodies)
        Ag = h0.copy()                     # rows [lin; ang about the origin]
        Ag[3:6] = h0[3:6] - skew(com) @ h0[0:3]
        fo = {}
        for f, fid in fids.items():
            fr = m.frames[fid]
            oMf = d.oMi[fr.parentJoint] * fr.placement
            J = fr.placement.inverse().toActionMatrix() @ Jl[fr.parentJoint]
            fo[f] = {"translation": oMf.translation.tolist(),
                     "rotation": oMf.rotation.tolist(), "jacobian": J.tolist()}
        out["samples"].append({
            "tau": (M @ acc + h).tolist(), "nle": h.tolist(), "gravity": g.tolist(),
            "com": com.tolist(), "mass_matrix": M.tolist(),
            "centroidal_momentum_matrix": Ag.tolist(), "frames": fo})
    if a.perturb:
        smp = out["samples"][-1]
        if a.perturb.startswith("f."):
            fkey = dict((c, k) for k, c in FRAME_QUANTITIES)[a.perturb]
            x = np.array(smp["frames"][frames[-1]][fkey])
        else:
            key = {v: k for k, v in SHORT.items()}[a.perturb]
            x = np.array(smp[key])
        x.flat[x.size // 2] += 1e-8 * max(1.0, float(np.linalg.norm(x)))
        if a.perturb.startswith("f."):
            smp["frames"][frames[-1]][fkey] = x.tolist()
        else:
            smp[key] = x.tolist()
    json.dump(out, sys.stdout)
    return 0


# --------------------------------------------------------------------------
# Main
# --------------------------------------------------------------------------

def fmt_err(e: float | None) -> str:
    if e is None:
        return "-"
    return "inf" if math.isinf(e) else f"{e:.1e}"


def print_table(results: list[Result]) -> None:
    w = max(len("robot"), *(len(r.robot) for r in results))
    head = f"{'robot':<{w}}  {'nq':>3} {'nv':>3}  " + " ".join(f"{c:>7}" for c in COLUMNS) + "  result"
    print(head)
    print("-" * len(head))
    for r in results:
        if r.skipped:
            print(f"{r.robot:<{w}}  {'':>3} {'':>3}  " + " ".join(f"{'-':>7}" for _ in COLUMNS)
                  + "  SKIPPED")
            continue
        cells = " ".join(f"{fmt_err(r.errs.get(c)) if r.errs else '-':>7}" for c in COLUMNS)
        print(f"{r.robot:<{w}}  {r.nq:>3} {r.nv:>3}  {cells}  {'ok' if r.ok else 'FAIL'}")
    print(f"(worst over samples/frames of max|err| / max(1, ||ref||); pass <= {TOL:g})")


def report(results: list[Result]) -> int:
    print()
    print_table(results)
    for r in results:
        for n in r.notes:
            print(f"  note  {r.robot}: {n}")
    failed = False
    for r in results:
        if r.skipped:
            print(f"\n!!! SKIPPED {r.robot}: {r.skipped} !!!")
        for p in r.problems:
            failed = True
            print(f"  FAIL  {r.robot}: {p}")
    n_ok = sum(r.ok for r in results)
    n_skip = sum(bool(r.skipped) for r in results)
    print(f"\n{n_ok} passed, {len(results) - n_ok - n_skip} failed, {n_skip} skipped")
    return 1 if failed else 0


def self_check(robots: list[Robot], nsamples: int, workdir: Path) -> int:
    fake = [sys.executable, str(Path(__file__).resolve()), "fake-eval"]
    results = []
    for robot in robots:
        print(f"self-check {robot.name} ...", flush=True)
        res = check_robot(robot, fake, nsamples, workdir)
        results.append(res)
        if res.skipped or res.problems:
            continue
        # Fixed base with a massive root link: the other mass convention.
        m = build_model(robot.urdf(), robot.floating)
        if m.inertias[0].mass > 0:
            r2 = check_robot(robot, fake, nsamples, workdir, ["--include-root-inertia"])
            r2.robot = robot.name + " [+root]"
            results.append(r2)
        # A perturbation of each quantity must be caught.
        for col in COLUMNS:
            rp = check_robot(robot, fake, 2, workdir, ["--perturb", col])
            if rp.ok or rp.errs.get(col, 0.0) <= TOL:
                res.problems.append(f"self-check: perturbing {col} went unnoticed")
    return report(results)


def main() -> int:
    if len(sys.argv) > 1 and sys.argv[1] == "fake-eval":
        # `oracle.py fake-eval eval URDF ...` (cmd + "eval" as tauforge gets it)
        rest = sys.argv[2:]
        # perturb/root flags come before "eval"; move them after.
        flags, i = [], 0
        while i < len(rest) and rest[i] != "eval":
            flags.append(rest[i])
            i += 1
        return fake_eval(rest[i + 1:] + flags)

    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--robot", action="append", default=[],
                    help="robot name (repeatable or comma-separated); default all")
    ap.add_argument("--samples", type=int, default=DEFAULT_SAMPLES)
    ap.add_argument("--tauforge", default=str(REPO / "target/release/tauforge"),
                    help="path to the tauforge binary")
    ap.add_argument("--keep", action="store_true",
                    help="keep the input/output JSON files (path is printed)")
    ap.add_argument("--self-check", action="store_true",
                    help="check the oracle against a Pinocchio-based stand-in for tauforge")
    ap.add_argument("--list", action="store_true", help="list the robots and exit")
    args = ap.parse_args()

    if args.list:
        for r in ROBOTS:
            print(f"{r.name:<28} {'floating' if r.floating else 'fixed':<8} "
                  f"{r.urdf()}  frames={','.join(r.frames)}")
        return 0

    names = [n for arg in args.robot for n in arg.split(",") if n]
    unknown = [n for n in names if n not in ROBOTS_BY_NAME]
    if unknown:
        ap.error(f"unknown robot(s) {unknown}; known: {sorted(ROBOTS_BY_NAME)}")
    robots = [ROBOTS_BY_NAME[n] for n in names] if names else ROBOTS

    for pkg, want in EXPECTED_VERSIONS.items():
        try:
            have = importlib.metadata.version(pkg)
        except importlib.metadata.PackageNotFoundError:
            have = "missing"
        if have != want:
            print(f"WARNING: {pkg} {have} installed, the oracle is pinned to {want}")
    print(f"pinocchio {pin.__version__}, numpy {np.__version__}, "
          f"example-robot-data at {erd_robots_dir()}")

    workdir = Path(tempfile.mkdtemp(prefix="tauforge-oracle-"))
    try:
        if args.self_check:
            return self_check(robots, args.samples, workdir)
        exe = Path(args.tauforge)
        if not exe.is_file() or not os.access(exe, os.X_OK):
            print(f"oracle: tauforge binary not found at {exe} "
                  "(cargo build --release -p tauforge-cli)", file=sys.stderr)
            return 1
        results = []
        for robot in robots:
            print(f"checking {robot.name} ...", flush=True)
            results.append(check_robot(robot, [str(exe)], args.samples, workdir))
        return report(results)
    finally:
        if args.keep:
            print(f"kept JSON files in {workdir}")
        else:
            shutil.rmtree(workdir, ignore_errors=True)


if __name__ == "__main__":
    sys.exit(main())
