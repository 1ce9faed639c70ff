# Sourced: starts one Xvfb on a free display for this shell, exports DISPLAY,
# and stops the server when the shell exits.
xvfb_display=90
while [ -e "/tmp/.X${xvfb_display}-lock" ]; do xvfb_display=$((xvfb_display + 1)); done
Xvfb ":${xvfb_display}" -screen 0 1280x1024x24 -nolisten tcp > /tmp/hexraycast-xvfb.log 2>&1 &
xvfb_pid=$!
trap 'kill $xvfb_pid 2>/dev/null || true' EXIT
export DISPLAY=":${xvfb_display}"
for _ in $(seq 100); do [ -e "/tmp/.X11-unix/X${xvfb_display}" ] && break; sleep 0.1; done
