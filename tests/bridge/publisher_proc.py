"""A planner process for the link tests: connects to 127.0.0.1:<port> and publishes on <key>.

Commands on stdin, one answer line each on stdout:
  publish [v_mps] [seq] [n]   publish the circle line (speed v, n points), optionally with
                              sequence number seq ('-': the next); answers the payload's sha256
  exit                    close publisher and session, answer "bye", exit 0
Extra argv: "--ros" also publishes the CDR keys (rmw_zenoh and ros2dds).
"""

import sys

from racebench.bridge import LinePublisher, RosTargets, open_session
from tests.bridge.helpers import circle_message, connect_config


def main() -> None:
    port, key = int(sys.argv[1]), sys.argv[2]
    ros = RosTargets("both") if "--ros" in sys.argv[3:] else None
    with open_session(connect_config(port)) as session, LinePublisher(session, key, ros=ros) as pub:
        print("ready", flush=True)
        for line in sys.stdin:
            cmd = line.split()
            if not cmd:
                continue
            if cmd[0] == "publish":
                v = float(cmd[1]) if len(cmd) > 1 else 2.0
                seq = int(cmd[2]) if len(cmd) > 2 and cmd[2] != "-" else None
                n = int(cmd[3]) if len(cmd) > 3 else 200
                att = pub.publish(circle_message(v_mps=v, n=n), sequence=seq)
                print(att.sha256, flush=True)
            elif cmd[0] == "exit":
                break
            else:
                print(f"unknown {cmd[0]}", flush=True)
    print("bye", flush=True)


if __name__ == "__main__":
    main()
