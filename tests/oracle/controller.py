#!/usr/bin/env python3
"""SciPy and Pinocchio checks of a tauforge `controller.json`.

For every entry of the gain schedule:

1. SciPy solves the Riccati equation for the exported minimal realization
   (A, B, Q, R): `scipy.linalg.solve_continuous_are` (or, for a design of
   kind "discrete", `solve_discrete_are` on the zero-order-hold pair at dt),
   and our K must match K_scipy = R^-1 B^T X (continuous) to a relative 1e-6
   (Frobenius norm).
2. The closed loop A - B K is Hurwitz, and sampled at dt with a ZOH
   (scipy.linalg.expm of the augmented matrix) its spectral radius is < 1.
3. Pinocchio recomputes Phi0 = M^-1 - M^-1 Jc^T (Jc M^-1 Jc^T)^+ Jc M^-1
   (Mason et al. 2014, eq. (5)) at q0 with the same contacts (flat: the
   frame's LOCAL 6-D Jacobian; point: the LOCAL_WORLD_ALIGNED linear rows),
   and B = [0; Phi0 S^T] (eq. (12)); ours must match to a relative 1e-9.

Usage: controller.py FILE.json [FILE.json ...]  (run by tests/oracle/run.sh
--controller FILE ...). Exit status 1 on any failure.
"""

import argparse
import json
import sys

import numpy as np
import pinocchio as pin
import scipy
import scipy.linalg as sl


def rel(a, b):
    return float(np.linalg.norm(a - b) / max(np.linalg.norm(b), np.finfo(float).tiny))


def zoh(a, b, dt):
    n, m = b.shape
    blk = np.zeros((n + m, n + m))
    blk[:n, :n] = a
    blk[:n, n:] = b
    e = sl.expm(blk * dt)
    return e[:n, :n], e[:n, n:]


def phi0_pinocchio(model, data, q0, contacts):
    pin.computeJointJacobians(model, data, q0)
    pin.updateFramePlacements(model, data)
    m = pin.crba(model, data, q0)
    m = np.triu(m) + np.triu(m, 1).T
    rows = []
    for c in contacts:
        fid = model.getFrameId(c["frame"])
        if fid >= len(model.frames):
            raise SystemExit(f"controller: Pinocchio has no frame {c['frame']!r}")
        if c["kind"] == "flat":
            rows.append(pin.getFrameJacobian(model, data, fid, pin.ReferenceFrame.LOCAL))
        else:
            rows.append(pin.getFrameJacobian(model, data, fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)[:3])
    jc = np.vstack(rows)
    minv = np.linalg.inv(m)
    jbar = minv @ jc.T @ np.linalg.pinv(jc @ minv @ jc.T, rcond=1e-10)
    return minv - jbar @ jc @ minv


def check_file(path, rtol_k, rtol_phi):
    with open(path) as f:
        d = json.load(f)
    model = pin.buildModelFromUrdf(d["urdf"], pin.JointModelFreeFlyer())
    data = model.createData()
    nv, nu = d["nv"], d["nu"]
    if model.nv != nv:
        print(f"{path}: Pinocchio nv {model.nv} != ours {nv}")
        return 1
    contacts = {c["name"]: c for c in d["contacts"]}
    sets = {s["name"]: [contacts[n] for n in s["contacts"]] for s in d["sets"]}
    discrete = d["controller"].get("design") == "discrete"
    dt = d["dt"]
    failures = 0
    for e in d["entries"]:
        a, b, q, r, k = (np.array(e[x], dtype=float) for x in ("A", "B", "Q", "R", "K"))
        # The state-input cross term of a contact-wrench cost (q_cop,
        # q_slide), present only when set: cost x'Qx + 2x'Nu + u'Ru.
        n = np.array(e["N"], dtype=float) if "N" in e else np.zeros(b.shape)
        if discrete:
            # Our DARE samples the cost by the rectangle rule (Q dt, R dt,
            # N dt); K is invariant to the common scale dt.
            ad, bd = zoh(a, b, dt)
            x = sl.solve_discrete_are(ad, bd, q, r, s=n)
            k_ref = np.linalg.solve(r + bd.T @ x @ bd, bd.T @ x @ ad + n.T)
        else:
            x = sl.solve_continuous_are(a, b, q, r, s=n)
            k_ref = np.linalg.solve(r, b.T @ x + n.T)
        err_k = rel(k, k_ref)
        re_max = float(np.max(np.linalg.eigvals(a - b @ k).real))
        ad, bd = zoh(a, b, dt)
        rho = float(np.max(np.abs(np.linalg.eigvals(ad - bd @ k))))
        q0 = np.array(e["q0"], dtype=float)
        phi = phi0_pinocchio(model, data, q0, sets[e["set"]])
        err_phi = rel(np.array(e["phi0"], dtype=float), phi)
        s_t = np.vstack([np.zeros((6, nu)), np.eye(nu)])
        b_full = np.array(e["B_full"], dtype=float)
        b_ref = np.vstack([np.zeros((nv, nu)), phi @ s_t])
        err_b = rel(b_full, b_ref)
        ok = err_k <= rtol_k and (discrete or re_max < 0.0) and rho < 1.0 and err_phi <= rtol_phi and err_b <= rtol_phi
        failures += not ok
        print(
            f"{d['robot']:>16} {e['pose']:>14} [{e['set']}] n={a.shape[0]:3d}: "
            f"|K-K_scipy|/|K_scipy| {err_k:.2e}, max Re(A-BK) {re_max:.3e}, rho(dt={dt}) {rho:.6f}, "
            f"|Phi0-pin|/|pin| {err_phi:.2e}, |B-pin|/|pin| {err_b:.2e} {'ok' if ok else 'FAIL'}"
        )
    return failures


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("files", nargs="+")
    ap.add_argument("--rtol-k", type=float, default=1e-6)
    ap.add_argument("--rtol-phi", type=float, default=1e-9)
    args = ap.parse_args()
    print(f"controller oracle: scipy {scipy.__version__}, pinocchio {pin.__version__}, numpy {np.__version__}")
    failures = sum(check_file(f, args.rtol_k, args.rtol_phi) for f in args.files)
    print(f"controller oracle: {'all entries pass' if failures == 0 else f'{failures} entries FAIL'}")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
