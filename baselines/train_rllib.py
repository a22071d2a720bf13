"""Train one shared residual policy for every UAV of the fleet with RLlib's PPO (needs ``pip install -e ".[rllib]"``).

    python baselines/train_rllib.py --scenario disturbed --num-env-runners 2 --iterations 50 --out runs/rllib
    python baselines/train_rllib.py --small-world --iterations 3 --num-env-runners 1 --train-batch-size 700  # smoke
    python baselines/train_rllib.py --address auto --num-env-runners 32 ...   # on a running Ray cluster

The logic lives in :mod:`aerial_print_env.training.rllib`; this is its command line.
"""

import sys

from aerial_print_env.training.rllib import main

if __name__ == "__main__":
    sys.exit(main())
