"""`footfall robot check NAME|PATH`: is a robot description ready to train on?"""

from __future__ import annotations

import argparse


def _check(args: argparse.Namespace) -> int:
    from footfall.robot.spec import load_robot
    from footfall.evaluation.robot_check import check_robot

    robot = load_robot(args.robot)
    record, problems = check_robot(robot)
    print(f"{robot.name}: {record['bodies']} bodies, {record['joints']} driven joints, "
          f"{record['model_mass_kg']:.3f} kg in the model ({robot.total_mass_kg:g} kg described)")
    for sim_name in ("mujoco", "pybullet"):
        r = record[sim_name]
        print(f"  {sim_name:8s} standing {2:g} s: base at {r['base_height_m']:.3f} m "
              f"(nominal {robot.nominal_base_height_m:g}), feet carry {r['feet_force_n']:.1f} N, "
              f"{'fell' if r['fell_at_s'] is not None else 'stood'}")
    for line in problems:
        print(f"  wrong: {line}")
    print(f"{robot.name}: " + ("ready to train" if not problems else f"{len(problems)} problems"))
    return 1 if problems else 0


def add_parser(sub) -> None:
    p = sub.add_parser("robot", help="check a robot description (docs/robots.md)",
                       description="Robot descriptions: a robot.toml beside the robot's URDF or MJCF.")
    actions = p.add_subparsers(dest="action", required=True, metavar="ACTION")
    check = actions.add_parser("check", help="compare the model in MuJoCo and PyBullet and stand it for 2 s",
                               description="Loads the robot's model in MuJoCo and in PyBullet, compares every "
                                           "body's mass, centre of mass and inertia and every driven joint's axis, "
                                           "origin and limits, then stands the robot at its nominal pose under "
                                           "its PD gains for 2 s in both. Prints what is wrong; exit status 1 if "
                                           "anything is, 2 for a description that cannot be read.",
                               epilog="Example: `footfall robot check bruce`.")
    check.add_argument("robot", help="a shipped robot's name (bruce), a robot.toml or its folder")
    check.set_defaults(func=_check)
