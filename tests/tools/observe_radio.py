"""An outside observer of a bismarc mission's radio mirror.

Connects with eclipse-zenoh (not bismarc's code) to the locators in the run
folder's zenoh.json, subscribes to bismarc/<mission-id>/radio/**, and when
report.json appears prints, as JSON, what it counted from the stamps alone:
frames, on-air bytes, lost frames and the peak bits of any 10 consecutive
ticks (1 s of simulated time) per sender. A stamp's bits_by_tick lists the
frame's bits in each tick it was on the air; a tick's bits are the sum over
the sender's frames, and the peak is the largest sum over a window of 10
consecutive ticks, overhead included, lost frames included.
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
bits = {}
for stamp, attached in stamps:
    s = senders.setdefault(stamp["sender"], {"frames": 0, "on_air_bytes": 0, "attached_bytes": 0, "lost": 0})
    s["frames"] += 1
    s["on_air_bytes"] += stamp["on_air_bytes"]
    s["attached_bytes"] += attached
    s["lost"] += 1 if stamp["lost"] else 0
    per_tick = bits.setdefault(stamp["sender"], {})
    for tick, b in stamp["bits_by_tick"]:
        per_tick[tick] = per_tick.get(tick, 0) + b


def peak(per_tick):
    # Any window's sum equals that of the window starting at its first busy tick.
    ticks = sorted(per_tick)
    best, total, lo = 0, 0, 0
    for hi, t in enumerate(ticks):
        total += per_tick[t]
        while ticks[lo] <= t - 10:
            total -= per_tick[ticks[lo]]
            lo += 1
        best = max(best, total)
    return best


for sender, per_tick in bits.items():
    senders[sender]["peak_bits_per_s"] = peak(per_tick)
print(json.dumps(senders), flush=True)
# zenoh's background threads can hold the interpreter at exit: leave now.
os._exit(0)
