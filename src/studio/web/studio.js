// The studio page: wires the network, parameter and viewport panels to the server's API. An edit
// goes to /api/set (the CLI's checks and messages), then the displayed node is cooked again.
import * as api from '/studio/api.js';
import { drawNetwork } from '/studio/network.js';
import { drawParams } from '/studio/params.js';
import { Viewport } from '/studio/viewport.js';

const state = { graph: null, catalogue: new Map(), selected: null, display: null, framed: false, cookTicket: 0,
                undo: [], redo: [], bounds: new Map(), cookError: null };
const status = document.getElementById('status');
const scrubber = document.getElementById('scrubber');
const scrubberValue = document.getElementById('scrubber-value');
const frameField = document.getElementById('frame');
// Made after the network is drawn: creating a WebGL context can take a second (software GL).
let viewport = null;
const counter = (key) => { document.body.dataset[key] = String(Number(document.body.dataset[key] || 0) + 1); };

function setStatus(text, isError = false) {
  status.textContent = text;
  status.classList.toggle('error', isError);
}

function node(name) {
  return state.graph.nodes.find((n) => n.name === name);
}

function redraw() {
  drawNetwork(document.getElementById('network'), state.graph, {
    selected: state.selected,
    display: state.display,
    failed: state.cookError && state.cookError.node,
    onSelect: (name) => { state.selected = name; redraw(); },
    onDisplay: (name) => { state.display = name; redraw(); recook(); },
  });
  const selected = node(state.selected);
  drawParams(document.getElementById('params'), document.getElementById('params-title'), selected,
             selected && state.catalogue.get(selected.type), edit, state.cookError);
}

function currentValue(name, param) {
  const target = node(name);
  if (param in target.params) return target.params[param];
  return state.catalogue.get(target.type).params.find((p) => p.name === param).default;
}

// Applies one edit on the server; returns the CLI's error text, or null. `history` is the stack
// the edit's inverse goes on (undo for a new edit or a redo, redo for an undo).
async function apply(name, param, value, history) {
  const start = performance.now();
  const before = currentValue(name, param);
  try {
    const answer = await api.setParam(name, param, value);
    node(name).params[param] = answer.value;
  } catch (error) {
    setStatus(error.message, true);
    return error.message;
  }
  history.push({ name, param, value: before });
  updateHistoryButtons();
  await recook(start);
  return null;
}

function edit(param, value, name = state.selected) {
  state.redo = [];
  return apply(name, param, value, state.undo);
}

const isVector = (v) => Array.isArray(v) && v.length === 3 && v.every((x) => typeof x === 'number');
const isNumber = (v) => typeof v === 'number';

// The clouds' shapes, from the parameters: primitive clouds by their centres and sizes, meshes
// (file_mesh, transform) by the bounds a cook last reported, moved by their translate since.
function gizmos() {
  const out = [];
  for (const n of state.graph.nodes) {
    const value = (param) => currentValue(n.name, param);
    if (['sphere', 'box', 'torus', 'cone'].includes(n.type)) {
      const center = value('center');
      const sizes = { sphere: ['radius'], box: ['size'], torus: ['major_radius', 'minor_radius'], cone: ['radius', 'height'] }[n.type];
      if (!isVector(center) || !sizes.every((s) => isNumber(value(s)) || isVector(value(s)))) continue;
      const gizmo = { node: n.name, param: 'center', shape: n.type, center, value: center };
      for (const s of sizes) gizmo[s] = value(s);
      out.push(gizmo);
    } else if (n.type === 'file_mesh' || n.type === 'transform') {
      const known = state.bounds.get(n.name), translate = value('translate');
      if (!known || !isVector(translate)) continue;
      const center = known.min.map((lo, axis) => (lo + known.max[axis]) / 2 + translate[axis] - known.translate[axis]);
      out.push({ node: n.name, param: 'translate', shape: 'box', center, value: translate, size: known.size });
    }
  }
  return out;
}

function rememberBounds(entries) {
  for (const e of entries) {
    const n = node(e.name);
    if (!n || !(n.type === 'file_mesh' || n.type === 'transform') || !e.output || !e.output.bounds) continue;
    const translate = currentValue(n.name, 'translate');
    if (isVector(translate)) state.bounds.set(n.name, { ...e.output.bounds, translate });
  }
}

async function moveGizmo(gizmo, value) {
  setStatus(`moving ${gizmo.node}.${gizmo.param} to [${value.join(', ')}]…`);
  const message = await edit(gizmo.param, value, gizmo.node);
  if (message) viewport.showGizmos(gizmos());
  else if (gizmo.node === state.selected) redraw();
  counter('moves');
}

async function step(from, to) {
  const change = from.pop();
  updateHistoryButtons();
  if (!change) return;
  await apply(change.name, change.param, change.value, to);
  if (change.name === state.selected) redraw();
}

function updateHistoryButtons() {
  document.getElementById('undo').disabled = !state.undo.length;
  document.getElementById('redo').disabled = !state.redo.length;
}

// The figures a status line gives: counts from the displayed node's report entry, then times
// (the round trip runs from the edit's request to the skeleton drawn).
function summary(answer, roundTrip) {
  const output = answer.entry.output || {};
  const counts = ['nodes', 'points', 'iterations', 'leaves', 'trees', 'faces']
    .filter((key) => typeof output[key] === 'number')
    .map((key) => `${output[key]} ${key}`);
  const cooked = answer.entries.filter((e) => e.cache === 'miss').map((e) => e.name);
  return `${answer.node}: ${counts.join(', ') || answer.entry.type}` +
         ` · cooked ${cooked.length ? cooked.join(', ') : 'nothing (all cached)'} in ${answer.seconds.toFixed(3)} s` +
         ` · round trip ${roundTrip.toFixed(3)} s`;
}

async function recook(start = performance.now()) {
  if (!state.display) return;
  const ticket = ++state.cookTicket;
  setStatus(`cooking ${state.display}…`);
  let answer;
  try {
    // The mesh gizmos need their nodes' bounds: ask for the entries of those not known yet.
    const unknown = state.graph.nodes.filter((n) => (n.type === 'file_mesh' || n.type === 'transform') && !state.bounds.has(n.name))
                                     .map((n) => n.name);
    answer = await api.cook(state.display, Number(frameField.value), !!(viewport && viewport.visible.points), unknown);
  } catch (error) {
    if (error.body && error.body.superseded) return;
    if (ticket === state.cookTicket) {
      setStatus(error.message, true);
      // A node's cook failed: its error goes to the node and the parameter, as the CLI says it.
      if (error.body && error.body.node) {
        state.cookError = { node: error.body.node, param: error.body.param || '', message: error.message };
        state.selected = error.body.node;
        redraw();
      }
    }
    return;
  }
  if (ticket !== state.cookTicket) return;  // a newer edit's cook is on its way
  if (state.cookError) {
    state.cookError = null;
    redraw();
  }
  rememberBounds(answer.entries);
  if (answer.points || !viewport.visible.points) viewport.showPoints(answer.points || null);
  viewport.showMesh(answer.mesh || null);
  viewport.showGizmos(gizmos());
  if (answer.skeleton) {
    const last = viewport.showSkeleton(answer.skeleton, !state.framed);
    state.framed = true;
    scrubber.max = last;
    scrubber.value = last;
    scrubberValue.textContent = `${last} of ${last}`;
  }
  const counts = viewport.counts;
  document.getElementById('layer-counts').textContent =
    `${counts.segments} segments · ${counts.points} points (${counts.killed} killed) · ${counts.leaves} leaves` +
    (counts.triangles ? ` · ${counts.triangles} triangles` : '') + ` · ${counts.gizmos} gizmos`;
  setStatus(summary(answer, (performance.now() - start) / 1000));
  state.lastCook = answer;
  counter('cooks');
}

for (const box of document.querySelectorAll('#layers input[data-layer]')) {
  box.addEventListener('change', () => {
    if (!viewport) return;
    viewport.setVisible(box.dataset.layer, box.checked);
    if (box.dataset.layer === 'points' && box.checked) recook();  // the server sends the points when asked (a cache hit)
  });
}
document.getElementById('skeleton-colour').addEventListener('change', (e) => viewport && viewport.colourSkeleton(e.target.value));
document.getElementById('skeleton-tubes').addEventListener('change', (e) => viewport && viewport.setSkeletonTubes(e.target.checked));
document.getElementById('point-colour').addEventListener('change', (e) => viewport && viewport.colourPoints(e.target.value));

// Renders the graph's first node of `type` at the current parameters, and shows the image.
async function renderImage(type, label) {
  const target = state.graph.nodes.find((n) => n.type === type);
  if (!target) {
    setStatus(`no ${type} node in this graph`, true);
    return;
  }
  const start = performance.now();
  setStatus(`rendering ${target.name} (${label})…`);
  let answer;
  try {
    answer = await api.render(target.name, Number(frameField.value));
  } catch (error) {
    if (!(error.body && error.body.superseded)) setStatus(error.message, true);
    return;
  }
  const image = document.getElementById('render-image');
  await new Promise((resolve) => { image.onload = resolve; image.onerror = resolve; image.src = answer.image; });
  const roundTrip = (performance.now() - start) / 1000;
  document.getElementById('render-caption').textContent =
    `${label}: ${target.name}, ${answer.width}×${answer.height}, frame ${answer.frame}, ${answer.seconds.toFixed(3)} s (round trip ${roundTrip.toFixed(3)} s) · click to close`;
  document.getElementById('render').hidden = false;
  document.body.dataset.renderNode = target.name;
  setStatus(`${label} of ${target.name} in ${answer.seconds.toFixed(3)} s · round trip ${roundTrip.toFixed(3)} s`);
  counter('renders');
}
document.getElementById('render-preview').addEventListener('click', () => renderImage('rop_preview', 'Embree preview'));
document.getElementById('render-povray').addEventListener('click', () => renderImage('rop_povray', 'POV-Ray frame'));
document.getElementById('render').addEventListener('click', () => { document.getElementById('render').hidden = true; });

function drawGallery() {
  const gallery = document.getElementById('gallery');
  gallery.replaceChildren();
  if (state.graph.gallery.length) {
    const served = document.createElement('button');
    served.id = 'open-served';
    served.textContent = 'served graph';
    served.title = 'open the graph `scatree serve` was started on again';
    served.classList.toggle('current', state.graph.current === 0);
    served.addEventListener('click', () => openTree(0));
    gallery.append(served);
  }
  for (const item of state.graph.gallery) {
    const image = document.createElement('img');
    image.src = item.thumbnail;
    image.dataset.id = item.id;
    image.title = `tree ${item.id} (seed ${item.seed}): click to open it`;
    image.classList.toggle('current', item.id === state.graph.current);
    image.addEventListener('click', () => openTree(item.id));
    gallery.append(image);
  }
}

async function openTree(id) {
  try {
    await api.open(id);
  } catch (error) {
    setStatus(error.message, true);
    return;
  }
  await load();
}

document.getElementById('randomize').addEventListener('click', async () => {
  setStatus('drawing a random tree…');
  try {
    await api.randomize();
  } catch (error) {
    if (!(error.body && error.body.superseded)) setStatus(error.message, true);
    return;
  }
  await load();
});

document.getElementById('save-as').addEventListener('click', async () => {
  const path = document.getElementById('save-as-path').value.trim();
  try {
    const answer = await api.saveAs(path);
    setStatus(`saved ${answer.path} (${answer.bytes} bytes)`);
  } catch (error) {
    setStatus(error.message, true);
  }
  counter('saves');
});

scrubber.addEventListener('input', () => {
  if (!viewport) return;
  const shown = viewport.showGrowth(Number(scrubber.value));
  scrubberValue.textContent = `${scrubber.value} of ${scrubber.max} (${shown} segments)`;
});

document.getElementById('undo').addEventListener('click', () => step(state.undo, state.redo));
document.getElementById('redo').addEventListener('click', () => step(state.redo, state.undo));

document.getElementById('save').addEventListener('click', async () => {
  try {
    const answer = await api.save();
    setStatus(`saved ${answer.path} (${answer.bytes} bytes)`);
  } catch (error) {
    setStatus(error.message, true);
  }
});

// Reads the current graph (at start, and after a tree of the gallery is opened) and cooks it.
async function load() {
  try {
    state.graph = await api.getGraph();
  } catch (error) {
    setStatus(error.message, true);
    return;
  }
  for (const spec of state.graph.catalogue) state.catalogue.set(spec.name, spec);
  document.getElementById('graph-path').textContent = state.graph.path;
  [frameField.min, frameField.max] = state.graph.frames;
  frameField.value = state.graph.frames[0];
  state.display = state.graph.display || null;
  state.selected = state.display;
  state.undo = [];
  state.redo = [];
  state.framed = false;
  state.bounds = new Map();
  updateHistoryButtons();
  redraw();
  drawGallery();
  if (!viewport) {
    await new Promise((resolve) => requestAnimationFrame(() => setTimeout(resolve)));
    viewport = new Viewport(document.getElementById('viewport'), { onGizmoMoved: moveGizmo });
    window.studio = { viewport, state };  // for tests and the console
  }
  if (!state.display) setStatus('no skeleton node to display: double-click a node to display it');
  await recook();
  counter('loads');
}

frameField.addEventListener('change', () => recook());
load();
