// One vehicle as drawn: its airframe from the airframe file (arms to each rotor's hub,
// rotor discs sized by commanded thrust, a blade that turns the rotor's way, a failed rotor
// dark with a cross), body axes, a trail and a label with its system id.
import {
  BoxGeometry, BufferAttribute, BufferGeometry, CylinderGeometry, Group, Line,
  LineBasicMaterial, Mesh, MeshBasicMaterial, MeshLambertMaterial, Vector3,
} from '/three.bundle.js';
import { attitudeToWorld, toNed, toWorld } from '/ned.js';

const TRAIL_POINTS = 4000;
const CW_COLOUR = 0xef6c00;
const CCW_COLOUR = 0x1e88e5;
const FAILED_COLOUR = 0x222222;
// Blade turn per frame at full command, rad: enough to read the direction, not a real rpm.
const BLADE_TURN = 0.5;

/** A line between two points of the vehicle's body frame (FRD, m). */
function segment(a, b, colour) {
  const g = new BufferGeometry().setFromPoints([toWorld(a), toWorld(b)]);
  return new Line(g, new LineBasicMaterial({ color: colour }));
}

export class Vehicle {
  constructor(model, scene, labels) {
    this.model = model;
    this.group = new Group();
    const span = Math.max(0.1, ...model.rotors.map(r => Math.hypot(...r.position_frd_m)));
    /** Hub to the farthest rotor, m: what the camera's distance is measured in. */
    this.span = span;
    const hub = span * 0.35;
    this.body = new Mesh(new BoxGeometry(hub, hub * 0.35, hub),
                         new MeshLambertMaterial({ color: 0xb0bec5 }));
    this.group.add(this.body);
    // The nose: a red box ahead of the body, so the front reads at a glance.
    const nose = new Mesh(new BoxGeometry(hub * 0.25, hub * 0.25, hub * 0.5),
                          new MeshBasicMaterial({ color: 0xe53935 }));
    nose.position.copy(toWorld([hub * 0.7, 0, 0]));
    this.group.add(nose);
    this.rotors = model.rotors.map(r => this.addRotor(r));
    // Body axes: forward red, right green, down blue.
    const axis = span * 1.1;
    this.group.add(segment([0, 0, 0], [axis, 0, 0], 0xff5252));
    this.group.add(segment([0, 0, 0], [0, axis, 0], 0x69f0ae));
    this.group.add(segment([0, 0, 0], [0, 0, axis], 0x448aff));
    scene.add(this.group);

    this.trailPositions = new Float32Array(TRAIL_POINTS * 3);
    const trailGeometry = new BufferGeometry();
    trailGeometry.setAttribute('position', new BufferAttribute(this.trailPositions, 3));
    trailGeometry.setDrawRange(0, 0);
    this.trail = new Line(trailGeometry, new LineBasicMaterial({ color: 0xffee58 }));
    this.trail.frustumCulled = false;
    scene.add(this.trail);
    this.trailLength = 0;

    this.label = document.createElement('div');
    this.label.className = 'label';
    labels.appendChild(this.label);
    this.sample = null;
  }

  addRotor(r) {
    const arm = new Mesh(new CylinderGeometry(0.008, 0.008, 1, 6),
                         new MeshLambertMaterial({ color: 0x78909c }));
    const hubWorld = toWorld(r.position_frd_m);
    arm.position.copy(hubWorld.clone().multiplyScalar(0.5));
    arm.scale.y = hubWorld.length();
    arm.quaternion.setFromUnitVectors(new Vector3(0, 1, 0), hubWorld.clone().normalize());
    this.group.add(arm);

    const colour = r.clockwise ? CW_COLOUR : CCW_COLOUR;
    const radius = r.diameter_m / 2;
    const disc = new Mesh(new CylinderGeometry(radius, radius, 0.004, 24),
                          new MeshBasicMaterial({ color: colour, transparent: true, opacity: 0.45 }));
    disc.position.copy(hubWorld);
    this.group.add(disc);
    const blade = new Mesh(new BoxGeometry(radius * 2, 0.006, radius * 0.15),
                           new MeshBasicMaterial({ color: colour }));
    blade.position.copy(hubWorld);
    this.group.add(blade);
    const cross = new Group();
    for (const sign of [1, -1]) {
      const bar = new Mesh(new BoxGeometry(radius * 2.2, 0.01, radius * 0.2),
                           new MeshBasicMaterial({ color: 0xff1744 }));
      bar.rotation.y = sign * Math.PI / 4;
      cross.add(bar);
    }
    cross.position.copy(hubWorld);
    cross.visible = false;
    this.group.add(cross);
    return { model: r, disc, blade, cross, colour, right: r.position_frd_m[1] > 0 };
  }

  /** Shows the vehicle as `sample` has it. */
  show(sample) {
    this.sample = sample;
    this.group.position.copy(toWorld(sample.position_ned_m));
    this.group.quaternion.copy(attitudeToWorld(sample.attitude));
    this.rotors.forEach((rotor, i) => {
      const u = sample.motors[i] ?? 0;
      const failed = sample.rotor_failed[i] ?? false;
      // Thrust grows with the square of rotor speed; the disc's area shows it.
      const size = 0.35 + 0.65 * Math.sqrt(Math.max(0, Math.min(1, u * u)));
      rotor.disc.scale.set(size, 1, size);
      rotor.disc.material.color.setHex(failed ? FAILED_COLOUR : rotor.colour);
      rotor.cross.visible = failed;
      if (!failed) {
        // Seen from above (−z body, world up), clockwise is a negative turn about world y.
        rotor.blade.rotation.y += (rotor.model.clockwise ? -1 : 1) * BLADE_TURN * u;
      }
    });
    this.label.textContent = `sys ${this.model.system_id} · ${sample.mode || '?'} · `
      + (sample.armed ? 'ARMED' : 'disarmed');
  }

  /** Adds the present position to the trail (a replay's jump back restarts it). */
  extendTrail() {
    const p = this.group.position;
    if (this.trailLength === TRAIL_POINTS) {
      this.trailPositions.copyWithin(0, 3);
      this.trailLength -= 1;
    }
    this.trailPositions.set([p.x, p.y, p.z], this.trailLength * 3);
    this.trailLength += 1;
    this.trail.geometry.setDrawRange(0, this.trailLength);
    this.trail.geometry.attributes.position.needsUpdate = true;
  }

  clearTrail() {
    this.trailLength = 0;
    this.trail.geometry.setDrawRange(0, 0);
  }

  /** Screen pixel of a world point through `camera` in a `width`×`height` view. */
  static pixel(world, camera, width, height) {
    const v = world.clone().project(camera);
    return [(v.x + 1) / 2 * width, (1 - v.y) / 2 * height];
  }

  /** What was drawn, read back from the rendered objects (the test hook's record). */
  probe(camera, width, height) {
    const world = new Vector3();
    this.group.updateMatrixWorld(true);
    this.body.getWorldPosition(world);
    const rotors = this.rotors.map(rotor => {
      const at = new Vector3();
      rotor.disc.getWorldPosition(at);
      return {
        name: rotor.model.name,
        right: rotor.right,
        screen: Vehicle.pixel(at, camera, width, height),
        failed: rotor.cross.visible,
        disc_scale: rotor.disc.scale.x,
      };
    });
    return {
      system_id: this.model.system_id,
      ned_m: toNed(world),
      screen: Vehicle.pixel(world, camera, width, height),
      rotors,
      t_s: this.sample ? this.sample.t_s : null,
      trail_points: this.trailLength,
    };
  }

  placeLabel(camera, width, height) {
    const [x, y] = Vehicle.pixel(this.group.position, camera, width, height);
    this.label.style.left = `${x}px`;
    this.label.style.top = `${y}px`;
  }
}
