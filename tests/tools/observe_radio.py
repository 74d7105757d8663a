"""An outside observer of a bismarc mission's radio mirror.

Connects with eclipse-zenoh (not bismarc's code) to the locators in the run
folder's zenoh.json, subscribes to bismarc/<mission-id>/radio/**, and when
report.json appears prints, as JSON, what it counted from the stamps alone:
frames and on-air bytes per sender.
"""
import json
import os
import sys
import time

import zenoh

run = sys.argv[1]
deadline = time.time() + 60
info = None
while time.time() < deadline and info is None:
    try:
        with open(run + "/zenoh.json") as f:
            info = json.load(f)
    except (OSError, ValueError):
        time.sleep(0.05)
if info is None:
    sys.exit("no zenoh.json in " + run)

conf = zenoh.Config()
conf.insert_json5("mode", '"peer"')
conf.insert_json5("scouting/multicast/enabled", "false")
# No shared memory: the observer leaves with os._exit and must leave nothing in /dev/shm.
conf.insert_json5("transport/shared_memory/enabled", "false")
conf.insert_json5("connect/endpoints", json.dumps(info["locators"]))
session = zenoh.open(conf)
stamps = []
sub = session.declare_subscriber(
    "bismarc/%s/radio/**" % info["mission_id"],
    lambda sample: stamps.append((json.loads(sample.payload.to_bytes()), len(sample.attachment.to_bytes()) if sample.attachment else 0)),
)
report = None
while time.time() < deadline and report is None:
    try:
        with open(run + "/report.json") as f:
            report = json.load(f)
    except (OSError, ValueError):
        time.sleep(0.1)
time.sleep(0.5)
senders = {}
for stamp, attached in stamps:
    s = senders.setdefault(stamp["sender"], {"frames": 0, "on_air_bytes": 0, "attached_bytes": 0})
    s["frames"] += 1
    s["on_air_bytes"] += stamp["on_air_bytes"]
    s["attached_bytes"] += attached
print(json.dumps(senders), flush=True)
# zenoh's background threads can hold the interpreter at exit: leave now.
os._exit(0)
