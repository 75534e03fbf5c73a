#!/usr/bin/env bash
# SAC vs DDPG under the same budget and seeds (paper §5.2): 3 seeds each, one run at a time
# (the machine has two shared cores), then one plot of all learning curves.
#   usage (from the repository root): experiments/sac/compare_sac_ddpg.sh OUT_DIR [EPISODES] [SEEDS...]
# Extra options for every training run (the same for both algorithms, e.g. the demonstrations
# of the shipped policy's recipe) come from the TRAIN_ARGS environment variable:
#   TRAIN_ARGS="--demonstrations 100 --bc-steps 12000 --dagger-rounds 4 --dagger-episodes 25 \
#     --critic-warmup-steps 4000 --learning-starts 0 --initial-entropy-coef 0.05 \
#     --validation-episodes 20 --validate-every 50" compare_sac_ddpg.sh runs/cmp_v5 800 0 1 2
# (the v5 comparison of README.md; SAC seed 0 there is the shipped run's first 800).
set -euo pipefail
out="${1:?usage: compare_sac_ddpg.sh OUT_DIR [EPISODES] [SEEDS...]}"
episodes="${2:-2000}"
shift $(( $# > 1 ? 2 : 1 ))
seeds=("$@")
if [ ${#seeds[@]} -eq 0 ]; then seeds=(0 1 2); fi
read -r -a extra <<< "${TRAIN_ARGS:-}"
for seed in "${seeds[@]}"; do
  for algo in sac ddpg; do
    python -m refuel_sac_training.train "$algo" --seed "$seed" --episodes "$episodes" \
      --out "$out/${algo}_seed${seed}" --no-progress --resume "${extra[@]}"
  done
done
python -m experiments.sac.compare "$out"
