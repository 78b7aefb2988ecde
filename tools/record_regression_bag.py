"""Record the regression bag: commands on /nl_command and the outputs the graph produced.

Starts the graph, starts our `ros2 bag record` (rosbag2 MCAP) on /nl_command, /grounded_ltl
and /plan, publishes each command of --commands (one a line) and waits for its /plan answer,
then stops the recorder and the graph. The bag goes to bags/<name>/ (metadata.yaml + .mcap).

Usage (after `source env.sh`): python tools/record_regression_bag.py [--name grounding_regression]
"""

from __future__ import annotations

import argparse
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import threading
import time
from collections import Counter
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "test"))
sys.path.insert(0, str(ROOT / "tools"))

from bag_decode import read_bag  # noqa: E402
from graph_client import TopicRecorder  # noqa: E402
from graph_fixture import start_graph, stop_graph  # noqa: E402

DEFAULT_COMMANDS = ROOT / "bags" / "regression_commands.txt"
TOPICS = ["/nl_command", "/grounded_ltl", "/plan"]


def main() -> int:
    """Record the bag."""
    from lang2ltl2_msgs.msg import GroundedLTL, Plan
    from lang2ltl2_ros.qos import STREAM_QOS
    from std_msgs.msg import String

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--name", default="grounding_regression")
    parser.add_argument("--commands", type=Path, default=DEFAULT_COMMANDS)
    parser.add_argument("--gap-s", type=float, default=2.0,
                        help="pause after each command's plan before the next command: replay "
                             "keeps the recorded timing, and a command that arrives before the "
                             "previous one is answered supersedes it (the latest command wins)")
    args = parser.parse_args()
    commands = [line.strip() for line in args.commands.read_text().splitlines()
                if line.strip() and not line.startswith("#")]
    out = ROOT / "bags" / args.name
    if out.exists():
        shutil.rmtree(out)
    graph = start_graph(Path(tempfile.mkdtemp(prefix="record_logs_")))
    recorder_process = subprocess.Popen(["ros2", "bag", "record", "-o", str(out), *TOPICS],
                                        stderr=subprocess.PIPE, text=True)
    matched = _watch_matches(recorder_process)
    listener = TopicRecorder({"/grounded_ltl": GroundedLTL, "/plan": Plan})
    try:
        publisher = listener.node.create_publisher(String, "/nl_command", STREAM_QOS)
        deadline = time.monotonic() + 60
        # Handshake: the grounding node and the bag recorder both subscribe to /nl_command.
        while listener.node.count_subscribers("/nl_command") < 2:
            if time.monotonic() > deadline:
                raise SystemExit("record: the recorder never subscribed to /nl_command")
            time.sleep(0.1)
        # ... and the recorder and this listener to each output (a busy machine matched
        # /plan before /grounded_ltl once, and the bag lacked the first answer)
        for topic in TOPICS[1:]:
            while listener.node.count_publishers(topic) < 1 or \
                    listener.node.count_subscribers(topic) < 2:
                if time.monotonic() > deadline:
                    raise SystemExit(f"record: nothing matched on {topic} in 60 s")
                time.sleep(0.1)
        # The counts above are the listener's view: the planner subscribes to /grounded_ltl
        # too, and a publisher may match the recorder seconds later (a recording lost the
        # first /plan messages so). Our recorder says when each subscription matched.
        while not matched.issuperset(TOPICS) and time.monotonic() < deadline:
            time.sleep(0.1)
        if not matched.issuperset(TOPICS):
            print(f"record: the recorder reported no match on {sorted(set(TOPICS) - matched)} "
                  "(a recorder that does not say so?); going on", file=sys.stderr)
        time.sleep(0.5)  # the publishers' side of the match
        for command in commands:
            publisher.publish(String(data=command))
            plan = listener.wait_for("/plan", lambda m, c=command: m.command == c, 120)
            print(f"recorded {command!r}: feasible={plan.feasible} {plan.reason}")
            time.sleep(args.gap_s)
        time.sleep(1.0)
    finally:
        recorder_process.send_signal(signal.SIGINT)
        recorder_process.wait(timeout=30)
        listener.close()
        stop_graph(graph)
    if recorder_process.returncode:
        return recorder_process.returncode
    counts = Counter(topic for topic, _, _ in read_bag(out))
    if any(counts[topic] != len(commands) for topic in TOPICS):
        print(f"record: the bag has {counts} messages, not {len(commands)} on each topic; "
              "record again", file=sys.stderr)
        return 1
    print(f"bag written to {out}: {len(commands)} messages on each of {', '.join(TOPICS)}")
    return 0


def _watch_matches(process: subprocess.Popen[str]) -> set[str]:
    """Pass the recorder's log through; return the set of topics it has said matched."""
    matched: set[str] = set()

    def read() -> None:
        assert process.stderr is not None
        for line in process.stderr:
            sys.stderr.write(line)
            found = _MATCHED.search(line)
            if found:
                matched.add(found[1])

    threading.Thread(target=read, daemon=True).start()
    return matched


_MATCHED = re.compile(r"Matched topic '([^']+)'")


if __name__ == "__main__":
    raise SystemExit(main())
