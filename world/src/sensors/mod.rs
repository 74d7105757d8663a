//! What a rover senses: stereo pair and goal camera rendered from the
//! terrain, inertial sensors, odometry, sun sensor, temperature, battery.
