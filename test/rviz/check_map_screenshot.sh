#!/usr/bin/env bash
# The rviz check of the map view (ctest rviz_map_screenshot): runs the demo (simulated camera -> cuboid chain ->
# EnclosureMap, no saved map), opens rviz with rviz/substation_map.rviz under Xvfb, saves a screenshot and
# asserts that the voxel map (height colours) and the enclosure boxes (their class colours) are in its pixels.
#   check_map_screenshot.sh CHECKER OUT.png
set -eo pipefail
checker="$1" out="$2"
repo="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
export ROS_HOSTNAME=localhost
export ROS_MASTER_URI="http://localhost:$((11500 + $$ % 400))"  # its own master, beside other tests
log="$(dirname "$out")/rviz_map_demo.log"
mkdir -p "$(dirname "$out")"
roslaunch substation_perception demo.launch rviz:=false box_depth:=false >"$log" 2>&1 &
launch_pid=$!
trap 'kill -INT $launch_pid 2>/dev/null || true; wait $launch_pid 2>/dev/null || true' EXIT
# rviz subscribes after its start-up; the map publishes latched markers every second. 35 s of the camera
# path (30 Hz) confirm every enclosure in view several times over.
sleep "${SP_MAP_WARMUP_S:-15}"
if ! kill -0 $launch_pid 2>/dev/null; then
  echo "the demo did not start (log $log):" >&2
  tail -20 "$log" >&2
  exit 1
fi
"$repo/scripts/rviz_screenshot" "$repo/rviz/substation_map.rviz" "$out" "${SP_MAP_SHOT_DELAY_S:-20}"
echo "screenshot: $out"
# Thresholds: a tenth of what a 1280x1024 screenshot of the bay shows (voxels ~200k pixels, the large
# cabinets ~25k, the white boxes ~3k), so a missing display fails and a slower machine does not.
"$checker" "$out" --map 20000 --class cabinet_large 2500 --class white_box 300
