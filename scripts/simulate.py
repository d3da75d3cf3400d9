"""Default run of LuGreBallScrew.fmu with fmpy: a torque profile through stick,
slip and reversals over the default experiment, and a short summary."""

import sys
from pathlib import Path

import numpy as np
from fmpy import simulate_fmu

ROOT = Path(__file__).resolve().parents[1]
PLANT = ROOT / "dist" / "LuGreBallScrew.fmu"


def main() -> int:
    t = np.arange(0.0, 20.0 + 1e-9, 0.004)
    torque = 0.15 * np.sin(2 * np.pi * 0.1 * t)
    inputs = np.array(list(zip(t, torque, np.zeros_like(t))),
                      dtype=[("time", float), ("u", float), ("T_load", float)])
    result = simulate_fmu(str(PLANT), input=inputs, output=["q", "qdot", "z", "T_f"],
                          output_interval=0.004)
    print(f"LuGreBallScrew, u = 0.15*sin(2*pi*0.1*t) N.m, 0..20 s at 4 ms:")
    print(f"  final q = {result['q'][-1]:+.9f} rad, qdot = {result['qdot'][-1]:+.6f} rad/s")
    print(f"  peak |qdot| = {np.abs(result['qdot']).max():.6f} rad/s, "
          f"peak |z| = {np.abs(result['z']).max():.6e} rad, peak |T_f| = {np.abs(result['T_f']).max():.6f} N.m")
    stuck = np.mean(np.abs(result["qdot"]) < 1e-4)
    print(f"  fraction of samples stuck (|qdot| < 1e-4 rad/s): {stuck:.3f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
