"""Pairs Pendulab's criterion figures with the peers' (bench/peers.py) and prints the ratios.

Usage: report.py PEERS.json OUT.json  (reads target/criterion/*/*/new/estimates.json)
"""

import json
import platform
import sys


def criterion_secs(group, name):
    with open(f"target/criterion/{group}/{name}/new/estimates.json") as handle:
        return json.load(handle)["mean"]["point_estimate"] * 1e-9


PAIRS = [
    ("closed loop, 10 s simulated", ("closed_loop", "all-effects_10s"), "closed_loop_10s",
     "Pendulab: all 11 effects, hybrid contacts, 8-bit interface; python-control: the rigid cart"),
    ("root locus, 1000 values", ("root_locus_1000", "pid_angle_loop_gain_s"), "root_locus_1000",
     "the PID angle loop in the gain, s-plane"),
    ("compare a 20 s record", ("identify_20s", "compare_0.5s_horizon"), "compare_20s",
     "Pendulab: nonlinear k-step prediction with restart states; python-control: linear forced response"),
    ("gray-box fit of K_c, J, f", ("identify_20s", "fit_white_box"), "fit_white_box_20s",
     "Pendulab: FitSession; scipy: least_squares on a batch-RK4 k-step prediction"),
]


def main():
    peers_path, out = sys.argv[1], sys.argv[2]
    with open(peers_path) as handle:
        peers = json.load(handle)
    rows = []
    print(f"{'workload':<30} {'Pendulab':>12} {'peer':>12} {'peer / Pendulab':>16}")
    for label, (group, name), peer_key, note in PAIRS:
        ours = criterion_secs(group, name)
        theirs = peers[peer_key]
        rows.append({"workload": label, "pendulab_secs": ours, "peer_secs": theirs,
                     "ratio": theirs / ours, "note": note})
        print(f"{label:<30} {ours * 1e3:>9.2f} ms {theirs * 1e3:>9.2f} ms {theirs / ours:>15.1f}x")
    diagnose = criterion_secs("identify_20s", "diagnose_all_candidates")
    print(f"{'diagnose (10 fits), Pendulab':<30} {diagnose * 1e3:>9.1f} ms")
    result = {
        "machine": {"platform": platform.platform(), "processor": platform.processor(),
                    "python": platform.python_version()},
        "peer_versions": peers.get("versions"),
        "pairs": rows,
        "pendulab_diagnose_secs": diagnose,
        "peer_fit": {"evaluations": peers.get("fit_white_box_evaluations"),
                     "cost": peers.get("fit_white_box_cost"),
                     "params": peers.get("fit_white_box_params")},
    }
    with open(out, "w") as handle:
        json.dump(result, handle, indent=2)
    print(f"written to {out}")


if __name__ == "__main__":
    main()
