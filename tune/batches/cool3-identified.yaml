# ABNFTSMC-TDE tuned on cool3 as its joints were identified (docs/pipeline.md, stage 3b).
# The main job runs it on the robot file it generates, whose joints name the identification
# files of stage 1:
#   smc tune --batch tune/batches/cool3-identified.yaml --robot OUT/cool3-identified.yaml
# There the plant, the converter and the controller's nominal model use the identified servo
# values, each joint draws k_t/R and k_t²/R jointly from its identification, and, with no
# assumed_latency_s here, the controller is told the largest identified read delay
# (docs/tune.md, "Identification feeds tuning"). On its own (robot: cool3, the datasheet
# values) it is an ordinary small batch. A small budget: about 4 evaluations per tuned gain.
schema: smc-batch/1
jobs:
  - name: cool3-identified-abnftsmc
    robot: cool3
    controller: abnftsmc
    scenarios: {train: 6, holdout: 6, seed: 1, duration_s: 4}
    ood: {count: 4}
    optimizer: {global: GN_CRS2_LM, global_evaluations_per_dimension: 3,
                local: LN_BOBYQA, local_evaluations_per_dimension: 2, seed: 1}
