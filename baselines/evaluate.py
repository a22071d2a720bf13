"""Evaluate plain SE(3), SE(3) with integral action and trained residual policies.

    python baselines/evaluate.py --out out/evaluate                       # the classical pair
    python baselines/evaluate.py --policy baselines/policies/residual_ppo_generalist.zip

The same as ``aerial-print evaluate``; the protocol (seeds, scenarios, episode window, ki) is in
baselines/configs/eval.yaml.
"""

import sys

from aerial_print_env.cli.main import main

if __name__ == "__main__":
    sys.exit(main(["evaluate", *sys.argv[1:]]))
