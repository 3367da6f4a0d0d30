// The viewport, in Y-up world units, with orbit, pan and zoom. Its layers:
// - the skeleton as line segments, or as tubes of its radii (six-sided, each segment from its
//   parent's radius to its own), coloured by depth, by tree or by radius. Segments are ordered by
//   the iteration that grew them, so the growth scrubber only changes how many are drawn;
// - the attraction points, coloured by cloud or by killed (grey) and alive (bright);
// - the leaf spots, as green points sized by their scale;
// - the mesh of a displayed mesh node;
// - the clouds' shapes as translucent gizmos. Dragging one moves it in the plane facing the camera,
//   and on release `onGizmoMoved(gizmo, newValue)` sets its centre or translate.
import * as THREE from '/three/build/three.module.js';
import { OrbitControls } from '/three/examples/jsm/controls/OrbitControls.js';

const kCloudHues = [0.58, 0.08, 0.8, 0.33, 0.0, 0.15, 0.5, 0.7];

// A base64 string as a typed array.
export function decode(text, Type) {
  const bytes = Uint8Array.from(atob(text), (c) => c.charCodeAt(0));
  return new Type(bytes.buffer, 0, bytes.length / Type.BYTES_PER_ELEMENT);
}

// The server's skeleton (its arrays in base64: positions and radius float32, the rest int32) with
// typed arrays in their place.
export function decodeSkeleton(s) {
  const leaves = s.leaves || { positions: '', scale: '' };
  return {
    count: s.count,
    positions: decode(s.positions, Float32Array),
    parent: decode(s.parent, Int32Array),
    radius: decode(s.radius, Float32Array),
    born: decode(s.born, Int32Array),
    depth: decode(s.depth, Int32Array),
    tree: decode(s.tree, Int32Array),
    leaves: { positions: decode(leaves.positions, Float32Array), scale: decode(leaves.scale, Float32Array) },
  };
}

export class Viewport {
  constructor(element, { onGizmoMoved } = {}) {
    this.element = element;
    this.onGizmoMoved = onGizmoMoved || (() => {});
    // The drawing buffer is kept so that tests (and screenshots) can read the canvas pixels.
    this.renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
    this.renderer.setPixelRatio(window.devicePixelRatio);
    this.renderer.setClearColor(0x26282c);
    element.append(this.renderer.domElement);
    this.scene = new THREE.Scene();
    this.scene.add(new THREE.HemisphereLight(0xffffff, 0x404040, 0.9));
    const sun = new THREE.DirectionalLight(0xffffff, 0.6);
    sun.position.set(3, 5, 2);
    this.scene.add(sun);
    this.camera = new THREE.PerspectiveCamera(40, 1, 0.01, 1000);
    this.camera.position.set(4, 3, 6);
    this.controls = new OrbitControls(this.camera, this.renderer.domElement);
    this.controls.addEventListener('change', () => this.render());
    this.scene.add(new THREE.GridHelper(4, 8, 0x555555, 0x3a3a3a));
    this.layers = { skeleton: null, points: null, leaves: null, mesh: null, gizmos: new THREE.Group() };
    this.scene.add(this.layers.gizmos);
    this.visible = { skeleton: true, points: false, leaves: true, mesh: true, gizmos: false };
    this.skeletonColour = 'depth';
    this.skeletonTubes = false;
    this.pointColour = 'cloud';
    this.skeleton = null;
    this.points = null;
    this.bornSorted = [];
    this.counts = { segments: 0, points: 0, killed: 0, leaves: 0, triangles: 0, gizmos: 0, tube_triangles: 0 };
    this.installDrag();
    new ResizeObserver(() => this.resize()).observe(element);
    this.resize();
  }

  resize() {
    const width = Math.max(1, this.element.clientWidth), height = Math.max(1, this.element.clientHeight);
    this.renderer.setSize(width, height);
    this.camera.aspect = width / height;
    this.camera.updateProjectionMatrix();
    this.render();
  }

  render() {
    for (const [name, object] of Object.entries(this.layers)) if (object) object.visible = this.visible[name];
    this.renderer.render(this.scene, this.camera);
  }

  setVisible(layer, on) {
    this.visible[layer] = on;
    this.render();
  }

  replace(layer, object) {
    const old = this.layers[layer];
    if (old) {
      this.scene.remove(old);
      old.geometry.dispose();
      old.material.dispose();
    }
    this.layers[layer] = object;
    if (object) this.scene.add(object);
  }

  // skeleton: {positions (flat xyz), parent, depth, tree, radius, born, leaves}, as the server
  // sends it (base64) or decoded. Returns the last birth iteration.
  showSkeleton(skeleton, frameCamera) {
    if (typeof skeleton.positions === 'string') skeleton = decodeSkeleton(skeleton);
    this.skeleton = skeleton;
    const { positions, parent, born } = skeleton;
    const order = [];
    for (let i = 0; i < parent.length; ++i) if (parent[i] >= 0) order.push(i);
    order.sort((a, b) => born[a] - born[b]);
    this.order = order;
    const geometry = this.skeletonTubes ? this.tubeGeometry(order) : this.lineGeometry(order);
    const material = this.skeletonTubes ? new THREE.MeshLambertMaterial({ vertexColors: THREE.VertexColors })
                                         : new THREE.LineBasicMaterial({ vertexColors: THREE.VertexColors });
    this.replace('skeleton', this.skeletonTubes ? new THREE.Mesh(geometry, material) : new THREE.LineSegments(geometry, material));
    this.counts.tube_triangles = this.skeletonTubes ? geometry.index.count / 3 : 0;
    this.colourSkeleton(this.skeletonColour);
    this.bornSorted = order.map((i) => born[i]);
    this.counts.segments = order.length;
    this.showLeaves(skeleton.leaves);
    if (frameCamera) this.frame(geometry);
    this.render();
    return this.bornSorted.length ? this.bornSorted[this.bornSorted.length - 1] : 0;
  }

  // Two vertices a segment, parent then child.
  lineGeometry(order) {
    const { positions, parent } = this.skeleton;
    const xyz = new Float32Array(order.length * 6);
    order.forEach((child, k) => {
      const p = parent[child];
      for (let axis = 0; axis < 3; ++axis) {
        xyz[6 * k + axis] = positions[3 * p + axis];
        xyz[6 * k + 3 + axis] = positions[3 * child + axis];
      }
    });
    const geometry = new THREE.BufferGeometry();
    geometry.setAttribute('position', new THREE.BufferAttribute(xyz, 3));
    geometry.setAttribute('color', new THREE.BufferAttribute(new Float32Array(order.length * 6), 3));
    return geometry;
  }

  // kTubeSides vertices round each end of a segment (the parent's radius, then the child's), and
  // 2 * kTubeSides triangles between them; the joints overlap, as the level set's spheres do.
  tubeGeometry(order) {
    const { positions, parent, radius } = this.skeleton;
    const sides = Viewport.kTubeSides, perSegment = 2 * sides;
    const xyz = new Float32Array(order.length * perSegment * 3), normal = new Float32Array(order.length * perSegment * 3);
    const index = new Uint32Array(order.length * sides * 6);
    const a = new THREE.Vector3(), b = new THREE.Vector3(), d = new THREE.Vector3(), u = new THREE.Vector3(), w = new THREE.Vector3();
    const n = new THREE.Vector3();
    order.forEach((child, k) => {
      const p = parent[child];
      a.fromArray(positions, 3 * p);
      b.fromArray(positions, 3 * child);
      d.subVectors(b, a);
      if (d.lengthSq() === 0) d.set(0, 1, 0);
      d.normalize();
      u.set(Math.abs(d.y) < 0.9 ? 0 : 1, Math.abs(d.y) < 0.9 ? 1 : 0, 0).cross(d).normalize();
      w.crossVectors(d, u);
      for (let end = 0; end < 2; ++end) {
        const centre = end ? b : a, r = radius[end ? child : p];
        for (let i = 0; i < sides; ++i) {
          const angle = (2 * Math.PI * i) / sides;
          n.copy(u).multiplyScalar(Math.cos(angle)).addScaledVector(w, Math.sin(angle));
          const at = 3 * (k * perSegment + end * sides + i);
          normal.set([n.x, n.y, n.z], at);
          xyz.set([centre.x + r * n.x, centre.y + r * n.y, centre.z + r * n.z], at);
        }
      }
      for (let i = 0; i < sides; ++i) {
        const j = (i + 1) % sides, base = k * perSegment;
        index.set([base + i, base + j, base + sides + i, base + j, base + sides + j, base + sides + i], 6 * (k * sides + i));
      }
    });
    const geometry = new THREE.BufferGeometry();
    geometry.setAttribute('position', new THREE.BufferAttribute(xyz, 3));
    geometry.setAttribute('normal', new THREE.BufferAttribute(normal, 3));
    geometry.setAttribute('color', new THREE.BufferAttribute(new Float32Array(order.length * perSegment * 3), 3));
    geometry.setIndex(new THREE.BufferAttribute(index, 1));
    geometry.computeBoundingSphere();
    return geometry;
  }

  // Lines or tubes: draws the skeleton again the other way.
  setSkeletonTubes(on) {
    this.skeletonTubes = on;
    if (this.skeleton) this.showSkeleton(this.skeleton, false);
  }

  // mode: depth, tree or radius (a thick branch bright, a twig dark).
  colourSkeleton(mode) {
    this.skeletonColour = mode;
    const lines = this.layers.skeleton;
    if (!lines || !this.skeleton) return;
    const { depth, tree, radius } = this.skeleton;
    const rgb = lines.geometry.attributes.color.array;
    let maxDepth = 1;
    for (const d of depth) maxDepth = Math.max(maxDepth, d);
    let maxRadius = 0;
    for (const r of radius) maxRadius = Math.max(maxRadius, r);
    const colour = new THREE.Color();
    const perSegment = this.skeletonTubes ? 2 * Viewport.kTubeSides : 2;  // vertices
    this.order.forEach((child, k) => {
      if (mode === 'tree') {
        colour.setHSL(kCloudHues[tree[child] % kCloudHues.length], 0.75, 0.55);
      } else if (mode === 'radius') {
        const t = maxRadius > 0 ? Math.sqrt(radius[child] / maxRadius) : 0;
        colour.setHSL(0.02 + 0.12 * t, 0.85, 0.2 + 0.6 * t);
      } else {
        colour.setHSL(0.08 + 0.25 * (depth[child] / maxDepth), 0.7, 0.35 + 0.3 * (depth[child] / maxDepth));
      }
      for (let v = 0; v < perSegment; ++v) rgb.set([colour.r, colour.g, colour.b], 3 * (perSegment * k + v));
    });
    lines.geometry.attributes.color.needsUpdate = true;
    this.render();
  }

  showLeaves(leaves) {
    if (!leaves || !leaves.positions.length) {
      this.replace('leaves', null);
      this.counts.leaves = 0;
      return;
    }
    const geometry = new THREE.BufferGeometry();
    geometry.setAttribute('position', new THREE.BufferAttribute(new Float32Array(leaves.positions), 3));
    const material = new THREE.PointsMaterial({ color: 0x5fcf4a, size: 0.035, sizeAttenuation: true });
    this.replace('leaves', new THREE.Points(geometry, material));
    this.counts.leaves = leaves.scale.length;
  }

  // points: {count, killed, positions, cloud, alive} (base64 float32, int32, uint8).
  showPoints(points) {
    if (!points) {
      this.replace('points', null);
      this.points = null;
      this.counts.points = this.counts.killed = 0;
      return;
    }
    const positions = decode(points.positions, Float32Array);
    this.points = { cloud: decode(points.cloud, Int32Array), alive: decode(points.alive, Uint8Array) };
    const geometry = new THREE.BufferGeometry();
    geometry.setAttribute('position', new THREE.BufferAttribute(positions, 3));
    geometry.setAttribute('color', new THREE.BufferAttribute(new Float32Array(positions.length), 3));
    const material = new THREE.PointsMaterial({ size: 3, sizeAttenuation: false, vertexColors: THREE.VertexColors });
    this.replace('points', new THREE.Points(geometry, material));
    this.counts.points = points.count;
    this.counts.killed = this.points.alive.reduce((n, a) => n + (a ? 0 : 1), 0);
    this.colourPoints(this.pointColour);
  }

  // mode: cloud (a hue per cloud id, killed points darker) or alive (alive red, killed grey).
  colourPoints(mode) {
    this.pointColour = mode;
    const layer = this.layers.points;
    if (!layer) return;
    const rgb = layer.geometry.attributes.color.array;
    const colour = new THREE.Color();
    const { cloud, alive } = this.points;
    for (let i = 0; i < alive.length; ++i) {
      if (mode === 'alive') colour.set(alive[i] ? 0xff5a4a : 0x6a6a6a);
      else colour.setHSL(kCloudHues[cloud[i] % kCloudHues.length], 0.8, alive[i] ? 0.6 : 0.3);
      rgb.set([colour.r, colour.g, colour.b], 3 * i);
    }
    layer.geometry.attributes.color.needsUpdate = true;
    this.render();
  }

  // mesh: {positions (base64 float32 xyz), indices (base64 uint32)}, or null.
  showMesh(mesh) {
    if (!mesh) {
      this.replace('mesh', null);
      this.counts.triangles = 0;
      return;
    }
    const geometry = new THREE.BufferGeometry();
    geometry.setAttribute('position', new THREE.BufferAttribute(decode(mesh.positions, Float32Array), 3));
    geometry.setIndex(new THREE.BufferAttribute(decode(mesh.indices, Uint32Array), 1));
    geometry.computeVertexNormals();
    this.replace('mesh', new THREE.Mesh(geometry, new THREE.MeshStandardMaterial({ color: 0x8a6a4f, roughness: 0.9 })));
    this.counts.triangles = mesh.triangles;
    this.render();
  }

  // gizmos: [{node, param, shape: sphere|box|torus|cone, center: [x, y, z], size...}].
  showGizmos(gizmos) {
    const group = this.layers.gizmos;
    for (const child of [...group.children]) {
      group.remove(child);
      child.geometry.dispose();
      child.material.dispose();
    }
    for (const gizmo of gizmos) {
      let geometry;
      if (gizmo.shape === 'sphere') geometry = new THREE.SphereBufferGeometry(gizmo.radius, 24, 16);
      else if (gizmo.shape === 'torus') geometry = new THREE.TorusBufferGeometry(gizmo.major_radius, gizmo.minor_radius, 12, 32);
      else if (gizmo.shape === 'cone') geometry = new THREE.ConeBufferGeometry(gizmo.radius, gizmo.height, 24);
      else geometry = new THREE.BoxBufferGeometry(...gizmo.size);
      if (gizmo.shape === 'torus') geometry.rotateX(Math.PI / 2);  // the engine's torus lies in the XZ plane
      if (gizmo.shape === 'cone') geometry.translate(0, gizmo.height / 2, 0);  // centre: the base disc's
      const material = new THREE.MeshBasicMaterial({ color: 0x4aa3ff, transparent: true, opacity: 0.18, depthWrite: false });
      const mesh = new THREE.Mesh(geometry, material);
      mesh.position.set(...gizmo.center);
      mesh.userData.gizmo = gizmo;
      group.add(mesh);
    }
    this.counts.gizmos = gizmos.length;
    this.render();
  }

  // Where a gizmo's centre is on the canvas, in CSS pixels from its top left (for tests).
  gizmoOnScreen(node) {
    const mesh = this.layers.gizmos.children.find((m) => m.userData.gizmo.node === node);
    if (!mesh) return null;
    mesh.geometry.computeBoundingSphere();
    const p = mesh.geometry.boundingSphere.center.clone().add(mesh.position).project(this.camera);
    const rect = this.renderer.domElement.getBoundingClientRect();
    return [(p.x + 1) / 2 * rect.width, (1 - p.y) / 2 * rect.height];
  }

  installDrag() {
    const canvas = this.renderer.domElement;
    const raycaster = new THREE.Raycaster();
    let drag = null;
    const ray = (event) => {
      const rect = canvas.getBoundingClientRect();
      const ndc = new THREE.Vector2(((event.clientX - rect.left) / rect.width) * 2 - 1, -((event.clientY - rect.top) / rect.height) * 2 + 1);
      raycaster.setFromCamera(ndc, this.camera);
      return raycaster.ray;
    };
    canvas.addEventListener('pointerdown', (event) => {
      if (!this.visible.gizmos || event.button !== 0) return;
      const hits = (raycaster.ray = ray(event), raycaster.intersectObjects(this.layers.gizmos.children));
      if (!hits.length) return;
      const mesh = hits[0].object;
      const normal = this.camera.getWorldDirection(new THREE.Vector3());
      const plane = new THREE.Plane().setFromNormalAndCoplanarPoint(normal, hits[0].point);
      drag = { mesh, plane, from: hits[0].point.clone(), start: mesh.position.clone() };
      this.controls.enabled = false;
      mesh.material.opacity = 0.35;
      canvas.setPointerCapture(event.pointerId);
      event.stopPropagation();
    }, true);
    canvas.addEventListener('pointermove', (event) => {
      if (!drag) return;
      const at = ray(event).intersectPlane(drag.plane, new THREE.Vector3());
      if (!at) return;
      drag.mesh.position.copy(drag.start).add(at.sub(drag.from));
      this.render();
    });
    const release = () => {
      if (!drag) return;
      const { mesh, start } = drag;
      drag = null;
      this.controls.enabled = true;
      mesh.material.opacity = 0.18;
      this.render();
      if (mesh.position.distanceTo(start) < 1e-4) return;
      const gizmo = mesh.userData.gizmo;
      const moved = mesh.position.toArray().map((v, axis) => Math.round((gizmo.value[axis] + v - gizmo.center[axis]) * 1000) / 1000);
      this.onGizmoMoved(gizmo, moved);
    };
    canvas.addEventListener('pointerup', release);
    canvas.addEventListener('pointercancel', release);
  }

  frame(geometry) {
    geometry.computeBoundingSphere();
    const { center, radius } = geometry.boundingSphere;
    if (!(radius > 0)) return;
    this.controls.target.copy(center);
    const distance = radius / Math.sin((this.camera.fov * Math.PI) / 360);
    this.camera.position.copy(center).add(new THREE.Vector3(0.6, 0.35, 1).normalize().multiplyScalar(distance));
    this.camera.near = distance / 100;
    this.camera.far = distance * 10;
    this.camera.updateProjectionMatrix();
    this.controls.update();
  }

  // Draws the segments grown by `iteration` (inclusive). Returns how many nodes that shows.
  showGrowth(iteration) {
    if (!this.layers.skeleton) return 0;
    let lo = 0, hi = this.bornSorted.length;
    while (lo < hi) {
      const mid = (lo + hi) >> 1;
      if (this.bornSorted[mid] <= iteration) lo = mid + 1; else hi = mid;
    }
    this.layers.skeleton.geometry.setDrawRange(0, this.skeletonTubes ? 6 * Viewport.kTubeSides * lo : 2 * lo);
    this.render();
    return lo;
  }
}

Viewport.kTubeSides = 6;
