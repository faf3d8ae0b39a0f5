"""The suite's Foxglove layout: what scripts/foxglove_layout.py writes with
Foxglove's SDK (the committed file is not stale), and every topic it shows
is in a `make demo` recording."""
import json
import re
import subprocess
import sys

import yaml

from conftest import REPO

LAYOUT = REPO / "docs" / "foxglove" / "coop_layout.json"


def test_the_committed_layout_is_what_the_sdk_writes():
    r = subprocess.run([sys.executable, str(REPO / "scripts" / "foxglove_layout.py"), "--check"],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr


def test_every_topic_the_layout_shows_is_recorded(demo_run):
    text = LAYOUT.read_text()
    json.loads(text)
    shown = set(re.findall(r'"(/[a-z_/]+?)(?:\.[^"]*)?"', text))
    meta = yaml.safe_load((demo_run["bag"] / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    recorded = {t["topic_metadata"]["name"] for t in meta["topics_with_message_count"] if t["message_count"]}
    assert shown and shown <= recorded, sorted(shown - recorded)
