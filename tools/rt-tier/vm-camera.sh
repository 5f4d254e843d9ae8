# The camera suite: teleop-camera on the kernel's vivid test driver (loaded at boot with the other
# modules, its dependencies by modules.sh), which offers YUYV and other uncompressed formats but no
# MJPEG, so the server encodes each frame (libjpeg). tests/rt-tier/test_rt_camera does the work: the
# server from a box config's [camera] table, its stream read over HTTP for CAMERA_S seconds, each
# part decoded at the configured size, the rate under camera.fps, the 503 for a missing device.
# Its `camera_*: value` figures go to the console as RT-INFO lines. Sourced by vm-suites.sh.
CAMERA_S=${CAMERA_S:-6} CAMERA_SIZE=${CAMERA_SIZE:-640x480} CAMERA_FPS=${CAMERA_FPS:-10}

s_camera() {
  ls -l /dev/video* 2>/dev/null
  RT_CAMERA_BIN=/bin/teleop-camera RT_CAMERA_S=$CAMERA_S RT_CAMERA_SIZE=$CAMERA_SIZE RT_CAMERA_FPS=$CAMERA_FPS test_rt_camera; local rc=$?
  grep '^camera_' /tmp/camera.log | sed 's/^/RT-INFO /' >&3
  grep -q SKIPPED /tmp/camera.log && { detail "test_rt_camera skipped: no vivid capture node (is vivid in the module list?)"; return 1; }
  [ $rc -eq 0 ] || { detail "test_rt_camera failed"; return 1; }
  local v; v() { sed -n "s/^camera_$1: //p" /tmp/camera.log | head -n1; }
  detail "vivid on $(v device) ($(v vivid_format_count) formats, YUYV among them, MJPEG $(v vivid_mjpeg)): $(v frames) JPEG frames of $(v size) in $(v span_s) s, $(v fps) fps (cap $(v fps_cap)), $(v bytes_per_frame) bytes/frame, dequeue to receipt p50 $(v latency_ms_p50) ms; 503 for a missing device"
}
