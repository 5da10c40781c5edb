"""`footfall export CHECKPOINT --out DIR`: what inference needs, for shipping (and ONNX)."""

from __future__ import annotations

import argparse

from footfall.errors import PolicyError
from footfall.validation import check_output_dir


def _main(args: argparse.Namespace) -> int:
    from footfall.controller.policy import export_policy, policy_from_checkpoint, read_checkpoint

    out = check_output_dir(args.out, "--out")
    # everything the export reads, checked before it writes: the actor's weights and the metadata
    # that runs them (a policy that loads)
    ckpt = read_checkpoint(args.checkpoint)
    if "actor_state_dict" not in ckpt:
        raise PolicyError(f"{args.checkpoint} has no actor weights (actor_state_dict): nothing to export")
    policy_from_checkpoint(ckpt, args.checkpoint)
    paths = export_policy(args.checkpoint, out, onnx=args.onnx)
    print("wrote " + ", ".join(map(str, paths)))
    return 0


def add_parser(sub) -> None:
    export = sub.add_parser("export", help="write a checkpoint's policy (weights, normaliser, metadata) for shipping",
                            description="Writes OUT/policy.pt (actor and normaliser only) and OUT/policy.json; "
                                        "with --onnx also OUT/policy.onnx for a robot's own controller.")
    export.add_argument("checkpoint")
    export.add_argument("--out", required=True, help="directory, e.g. footfall/policies/ls")
    export.add_argument("--onnx", action="store_true",
                        help="also write policy.onnx: obs (B, obs_dim) -> actions (B, joints), normaliser folded in "
                             "(needs the onnx package: pip install -e \".[onnx]\")")
    export.set_defaults(func=_main)
