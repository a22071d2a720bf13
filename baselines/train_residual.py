"""Train a residual policy on AerialPrint-v0 (PPO by default, SAC with --algo sac).

    python baselines/train_residual.py --config baselines/configs/ppo.yaml --seed 0 --out runs/ppo
    tensorboard --logdir runs/ppo/tb
"""

import sys

from aerial_print_env.training.cli import main

if __name__ == "__main__":
    sys.exit(main())
