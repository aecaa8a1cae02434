// The one place the page leaves the project's frames. quadsitl speaks NED (north, east,
// down) inertial and FRD (forward, right, down) body; three.js draws in a right-handed world
// with y up. World x = east, y = up, z = south: the map is a proper rotation (determinant
// +1), so it also converts a body-to-NED quaternion by mapping its vector part, and FRD
// body points by the same formula as NED points (the vehicle's group carries the attitude).
import { Quaternion, Vector3 } from '/three.bundle.js';

/** A NED (or FRD) vector, m, as a three.js world (or vehicle-group) vector. */
export function toWorld([n, e, d]) {
  return new Vector3(e, -d, -n);
}

/** A three.js world vector back in NED, m (what the test hook reports). */
export function toNed(v) {
  return [-v.z, v.x, -v.y];
}

/** A quaternion [w, x, y, z], body FRD to NED, as the vehicle group's world rotation. */
export function attitudeToWorld([w, x, y, z]) {
  // three.js orders (x, y, z, w); the vector part maps as toWorld does.
  return new Quaternion(y, -z, -x, w);
}

/** Yaw (heading from north toward east, rad) of a body-to-NED quaternion. */
export function yawOf([w, x, y, z]) {
  return Math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z));
}

/** Roll and pitch, rad, of a body-to-NED quaternion (ZYX Euler angles). */
export function rollPitchOf([w, x, y, z]) {
  const roll = Math.atan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y));
  const pitch = Math.asin(Math.max(-1, Math.min(1, 2 * (w * y - z * x))));
  return [roll, pitch];
}
