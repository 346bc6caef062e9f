"""Write a teaching session as a robot driver would record it: the arm7
example's eight demonstrations played one after another as
``sensor_msgs/JointState`` messages on ``/joint_states``, at 250 Hz with
0.5 ms of jitter on the header stamps, 1.5 s of rest before and after each
and 3 s without messages between them (the recorder paused while the arm is
put back), the joints in a shuffled order in every message and a gripper
joint the arm's chain does not have; written with ``rosbags`` as a ROS 1 bag
(``teach.bag``) or a ROS 2 bag (a folder ``teach``). Run from anywhere::

    python examples/tasks/make_teach_bag.py OUT_FOLDER [--ros2]

then ``reachrl demos inspect``, ``check``, ``learn`` and ``export`` on
``teach.toml`` copied beside it (the README walks through it).
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
#: The recorder's rate (Hz), its stamps' jitter (s, uniform +-), the rest
#: around every demonstration and the silence between two (s).
RATE, JITTER, REST, SILENCE = 250.0, 0.5e-3, 1.5, 3.0
#: The start of the recording (header stamps, seconds since the epoch).
EPOCH = 1_765_000_000.0


def session(demos: Sequence[np.ndarray], dt: float, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """The stamps and joint values of one session holding every demonstration
    (uniform samples of step ``dt``), sampled at :data:`RATE` with jitter,
    the arm at rest for :data:`REST` seconds around each one and
    :data:`SILENCE` seconds of no messages between two."""
    rng = np.random.default_rng(seed)
    times, rows, t0 = [], [], 0.0
    for q in demos:
        T = (len(q) - 1) * dt
        knots = np.r_[-REST, 0.0, dt * np.arange(len(q)), T + REST]
        values = np.vstack([q[:1], q[:1], q, q[-1:]])
        # the knot at 0 repeats the first sample: rest up to the start
        knots, idx = np.unique(knots, return_index=True)
        values = values[idx]
        n = int((T + 2 * REST) * RATE)
        local = -REST + np.arange(n) / RATE
        stamp = local + rng.uniform(-JITTER, JITTER, n)
        stamp = np.clip(stamp, local - JITTER, local + JITTER)
        q_at = np.column_stack([np.interp(stamp, knots, values[:, j]) for j in range(q.shape[1])])
        times.append(t0 + stamp + REST)
        rows.append(q_at)
        t0 += T + 2 * REST + SILENCE
    return np.concatenate(times), np.vstack(rows)


def write_joint_states(
    path: str | Path, times: np.ndarray, positions: np.ndarray, names: Sequence[str], ros2: bool = False, seed: int = 0
) -> Path:
    """Write the samples as JointState messages on ``/joint_states`` with
    header stamps :data:`EPOCH` + ``times``, each message's joints shuffled
    and a ``gripper`` joint added; received 2 ms after their stamps."""
    from rosbags.typesys import Stores, get_typestore

    rng = np.random.default_rng(seed)
    store = get_typestore(Stores.ROS2_HUMBLE if ros2 else Stores.ROS1_NOETIC)
    t = store.types
    msgtype = "sensor_msgs/msg/JointState"
    all_names = [*names, "gripper"]
    path = Path(path)

    def message(i: int, stamp_ns: int):  # type: ignore[no-untyped-def]
        order = rng.permutation(len(all_names))
        values = np.r_[positions[i], 0.04][order]
        header = {"stamp": t["builtin_interfaces/msg/Time"](sec=stamp_ns // 10**9, nanosec=stamp_ns % 10**9), "frame_id": ""}
        if not ros2:
            header["seq"] = i
        empty = np.zeros(0)
        return t[msgtype](
            header=t["std_msgs/msg/Header"](**header),
            name=[all_names[k] for k in order],
            position=values.astype(np.float64),
            velocity=empty,
            effort=empty,
        )

    stamps = (np.round((EPOCH + times) * 1e9)).astype(np.int64)
    if ros2:
        from rosbags.rosbag2 import Writer as Writer2

        with Writer2(path, version=8) as w2:
            con = w2.add_connection("/joint_states", msgtype, typestore=store)
            for i, s in enumerate(stamps):
                w2.write(con, int(s) + 2_000_000, store.serialize_cdr(message(i, int(s)), msgtype))
    else:
        from rosbags.rosbag1 import Writer as Writer1

        with Writer1(path) as w1:
            con = w1.add_connection("/joint_states", msgtype, typestore=store)
            for i, s in enumerate(stamps):
                w1.write(con, int(s) + 2_000_000, store.serialize_ros1(message(i, int(s)), msgtype))
    return path


def main(argv: Sequence[str] | None = None) -> int:
    from reachrl.imitation.demos import Demonstrations

    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("out", help="the folder the bag is written to")
    parser.add_argument("--ros2", action="store_true", help="a ROS 2 bag folder 'teach' instead of 'teach.bag'")
    args = parser.parse_args(argv)
    demos = Demonstrations.load(HERE / "arm7_demos.csv")
    times, positions = session(demos.trajectories, demos.dt)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    bag = write_joint_states(out / ("teach" if args.ros2 else "teach.bag"), times, positions, demos.joint_names, args.ros2)
    print(f"wrote {bag}: {len(times)} JointState messages, {len(demos)} demonstrations")
    return 0


if __name__ == "__main__":
    sys.exit(main())
