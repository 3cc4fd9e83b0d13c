# Low-curvature sine from scattered starting positions (paper 6.1).
name: sine
description: sine path, 3 m amplitude over 60 m wavelength, scattered start
duration_s: 40
trucks: 3
target_speed: 5.0
path: {type: sine, length: 400, amplitude: 3.0, wavelength: 60}
path_known_to_followers: false
start: {gap: 6.0, scatter: 1.5}
link: {rate_hz: 50, latency_s: 0.01, drop: 0.02}
