// camera.mjs - an orbit camera: drag to rotate, wheel (or pinch) to zoom,
// shift-drag or right-drag to pan. Column-major 4x4 matrices as WebGL wants.

function perspective(fovy, aspect, near, far) {
  const f = 1 / Math.tan(fovy / 2), nf = 1 / (near - far);
  return new Float32Array([f / aspect, 0, 0, 0, 0, f, 0, 0, 0, 0, (far + near) * nf, -1, 0, 0, 2 * far * near * nf, 0]);
}

function lookAt(eye, target, up) {
  let zx = eye[0] - target[0], zy = eye[1] - target[1], zz = eye[2] - target[2];
  let l = Math.hypot(zx, zy, zz) || 1;
  zx /= l; zy /= l; zz /= l;
  let xx = up[1] * zz - up[2] * zy, xy = up[2] * zx - up[0] * zz, xz = up[0] * zy - up[1] * zx;
  l = Math.hypot(xx, xy, xz) || 1;
  xx /= l; xy /= l; xz /= l;
  const yx = zy * xz - zz * xy, yy = zz * xx - zx * xz, yz = zx * xy - zy * xx;
  return new Float32Array([
    xx, yx, zx, 0, xy, yy, zy, 0, xz, yz, zz, 0,
    -(xx * eye[0] + xy * eye[1] + xz * eye[2]),
    -(yx * eye[0] + yy * eye[1] + yz * eye[2]),
    -(zx * eye[0] + zy * eye[1] + zz * eye[2]), 1,
  ]);
}

export class OrbitCamera {
  constructor(element) {
    this.target = [0, 0, 0];
    this.radius = 1;
    this.distance = 3;
    this.yaw = 0.6;
    this.pitch = 0.25;
    this.up = [0, 1, 0];
    this.attach(element);
  }

  // frames a bounding box [min, max]; upAxis 1 (y) or 2 (z)
  fit(min, max, upAxis) {
    this.target = [0, 1, 2].map((a) => (min[a] + max[a]) / 2);
    this.radius = Math.max(1e-9, Math.hypot(max[0] - min[0], max[1] - min[1], max[2] - min[2]) / 2);
    this.distance = this.radius * 2.6;
    this.up = upAxis === 2 ? [0, 0, 1] : [0, 1, 0];
  }

  eye() {
    const cp = Math.cos(this.pitch), sp = Math.sin(this.pitch);
    const cy = Math.cos(this.yaw), sy = Math.sin(this.yaw), d = this.distance, t = this.target;
    if (this.up[2] === 1) return [t[0] + d * cp * sy, t[1] - d * cp * cy, t[2] + d * sp];
    return [t[0] + d * cp * sy, t[1] + d * sp, t[2] + d * cp * cy];
  }

  view() {
    return lookAt(this.eye(), this.target, this.up);
  }

  projection(aspect) {
    return perspective(0.75, aspect, this.distance / 100, this.distance + this.radius * 4);
  }

  attach(el) {
    let last = null, mode = 'rotate';
    el.addEventListener('contextmenu', (e) => e.preventDefault());
    el.addEventListener('pointerdown', (e) => {
      last = [e.clientX, e.clientY];
      mode = e.button === 2 || e.shiftKey ? 'pan' : 'rotate';
      el.setPointerCapture(e.pointerId);
    });
    el.addEventListener('pointerup', () => { last = null; });
    el.addEventListener('pointermove', (e) => {
      if (!last) return;
      const dx = e.clientX - last[0], dy = e.clientY - last[1];
      last = [e.clientX, e.clientY];
      if (mode === 'rotate') {
        this.yaw -= dx * 0.008;
        this.pitch = Math.max(-1.55, Math.min(1.55, this.pitch + dy * 0.008));
      } else {
        const v = this.view(), s = this.distance * 0.0015;
        for (let a = 0; a < 3; a++) this.target[a] += (-dx * v[a * 4] + dy * v[a * 4 + 1]) * s;
      }
    });
    el.addEventListener('wheel', (e) => {
      e.preventDefault();
      this.distance = Math.max(this.radius * 0.2, Math.min(this.radius * 20, this.distance * Math.exp(e.deltaY * 0.001)));
    }, { passive: false });
  }
}
