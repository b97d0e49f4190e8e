#!/usr/bin/env python3
"""The deviations that bootstrapped whole-arm fits report, against the spread of a validation's
noise seeds (docs/identify.md, "The bootstrap re-run, against 24 seeds"): per fit and on the
fits' mean, how many of the parameters are within a factor 1.5, and how many exact deviations
would be by chance, the reference's spread and the bootstrap's both taken as log-normal with
relative uncertainty 1/√(2(K − 1)) for K seeds or replicas.
  scripts/bootstrap-vs-seeds.py VALIDATION_DIR SEEDS REPLICAS FIT_DIR...
VALIDATION_DIR/seed1..SEEDS/whole-arm/ are the seeds' fits (scripts/whole-arm-validation.sh);
each FIT_DIR is an `smc identify --whole-arm --bootstrap REPLICAS --out FIT_DIR` output."""
import json
import math
import statistics
import sys

from identification_fields import read_ident, read_payload_mass

if len(sys.argv) < 5:
    sys.exit(__doc__)
ref_dir, seeds, replicas, fits = sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), sys.argv[4:]
with open(f"{ref_dir}/truth.json") as f:
    joints = list(json.load(f)["joints"])
names = ["torque_constant_nm_per_a", "resistance_ohm", "armature_kg_m2", "coulomb_nm",
         "static_nm", "viscous_nm_s_per_rad"]


def estimates(d):
    """{(joint, name): (value, stddev)} of one fit's output directory, the payload's mass too."""
    e = {}
    for j in joints:
        p = read_ident(f"{d}/{j}.identification.yaml")
        for n in names:
            e[(j, n)] = p[n]
    e[("payload", "mass_kg")] = read_payload_mass(f"{d}/whole-arm.yaml")
    return e


seed_fits = [estimates(f"{ref_dir}/seed{s}/whole-arm") for s in range(1, seeds + 1)]
keys = list(seed_fits[0])
spread = {k: statistics.stdev([e[k][0] for e in seed_fits]) for k in keys}


def within(ratios):
    return sum(1 / 1.5 <= r <= 1.5 for r in ratios)


def chance(*relative_uncertainties):
    sigma = math.hypot(*relative_uncertainties)
    return len(keys) * math.erf(math.log(1.5) / (sigma * math.sqrt(2.0)))


per_fit = []
for d in fits:
    e = estimates(d)
    r = [e[k][1] / spread[k] for k in keys]
    per_fit.append(r)
    print(f"{d}: {within(r)} of {len(keys)} within a factor 1.5 ({min(r):.2f}–{max(r):.2f}, "
          f"geometric mean {statistics.geometric_mean(r):.2f})")
mean = [statistics.mean(r[i] for r in per_fit) for i in range(len(keys))]
print(f"the {len(fits)} fits' mean: {within(mean)} of {len(keys)} ({min(mean):.2f}–{max(mean):.2f}, "
      f"geometric mean {statistics.geometric_mean(mean):.2f})")
for k, m in zip(keys, mean):
    print(f"  {k[0]} {k[1]}: " + " ".join(f"{r[keys.index(k)]:.2f}" for r in per_fit) +
          f", mean {m:.2f}")
ref_u = 1 / math.sqrt(2 * (seeds - 1))
boot_u = 1 / math.sqrt(2 * (replicas - 1))
print(f"by chance, against {seeds} seeds: exact deviations {chance(ref_u):.1f} of {len(keys)}; "
      f"a bootstrap of {replicas}: {chance(ref_u, boot_u):.1f} for one fit, "
      f"{chance(ref_u, boot_u / math.sqrt(len(fits))):.1f} for the mean of {len(fits)}")
