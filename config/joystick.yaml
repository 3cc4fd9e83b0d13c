# convoy-station --joystick: how a gamepad drives truck 1 (joystick commands: speed and
# steering, sent at the station's re-send rate). Every key is required; a value outside
# its range, an unknown key or a missing key stops the station at start-up with an error
# naming this file, the line and the key (app/station/src/joystick_config.cpp).
#
# For an Xbox 360/One pad or a Logitech F710 in XInput mode (switch on the back at X),
# both driven by the kernel's xpad driver: sticks ABS_X/ABS_Y (left) and ABS_RX/ABS_RY
# (right), each [-32768, 32767] with ABS_Y growing downwards; the left shoulder button is
# BTN_TL. `evtest /dev/input/eventN` shows a pad's names and ranges. Axis ranges are not
# set here: the station reads them from the device (its absinfo minimum and maximum).

speed:
  axis: ABS_Y          # the evdev absolute axis for speed: the left stick, up and down
  inverted: true       # true: the axis' minimum is full speed (ABS_Y is smallest pushed up). Forward only: the other half of the stick is speed 0 (truck 1 takes no reverse)
  full_speed: 2.0      # [m/s] speed at full deflection, allowed [0.01, 12]; at most truck 1's vehicle.speed_max (config/controller.yaml, 10 m/s), which refuses a faster command whole and keeps its last one

steer:
  axis: ABS_RX         # the evdev absolute axis for steering: the right stick, left and right
  inverted: true       # true: the axis' minimum is full steering to the left (ABS_RX grows to the right; steering is positive to the left)
  full_steer: 0.45     # [rad] steering at full deflection, allowed [0.01, 0.8]; at most truck 1's vehicle.steer_max (config/controller.yaml, 0.45 rad), which refuses more whole

deadman: BTN_TL        # the dead-man button (evdev key code): speed 0 unless it is held (Xbox LB, F710 LB)
dead_zone: 0.1         # [-] stick travel around the centre that counts as centred, as a fraction of the half range; the rest is rescaled to reach full at full deflection, allowed [0, 0.5]
timeout_s: 0.5         # [s] no evdev event at all this long with the dead-man held is a lost joystick (one stop, then silence: truck 1 stops on its 1 s station timeout; release and press the dead-man to drive again), allowed 0 (off) or [0.05, 5]. A pad sends events only when something changes: a stick held dead still (pinned at full deflection) for this long trips it too
