// The parameter panel, generated from the node type's declarations in the catalogue: numbers as
// sliders within their range, enums as selects, vectors as fields, strings and expressions as
// text; the doc as a tooltip. An edit calls onEdit(param, value), which resolves to an error
// message (shown at the parameter, the CLI's own text) or null.
const kVectorSize = { int2: 2, float2: 2, float3: 3 };

function tooltip(spec) {
  const range = spec.min !== null && spec.max !== null ? ` [${spec.min}, ${spec.max}]` : '';
  return `${spec.doc}${spec.units ? ' (' + spec.units + ')' : ''}${range}`;
}

// A slider's span: the declared range where it is a human one for the value, else a few times
// the value (within the range); its step a power of ten, so typed values stay exact.
function sliderRange(spec, value) {
  const integer = spec.type === 'int';
  let lo = spec.min ?? -1e6, hi = spec.max ?? 1e6;
  const reach = Math.max(Math.abs(value) * 4, integer ? 10 : 1e-3);
  if (hi - lo > 2 * reach) {
    lo = Math.max(lo, value >= 0 ? 0 : -reach);
    hi = Math.min(hi, value <= 0 && value !== 0 ? 0 : reach);
  }
  const step = integer ? 1 : 10 ** Math.floor(Math.log10((hi - lo) / 500));
  if (spec.min_exclusive && lo <= spec.min) lo = spec.min + step;
  if (spec.max_exclusive && hi >= spec.max) hi = spec.max - step;
  return { lo, hi, step };
}

function input(type, attributes = {}) {
  const element = document.createElement(type === 'select' ? 'select' : 'input');
  if (type !== 'select') element.type = type;
  Object.assign(element, attributes);
  return element;
}

function field(spec, value, commit) {
  const isNumber = spec.type === 'int' || spec.type === 'float';
  if (typeof value === 'string' && (isNumber || spec.type in kVectorSize || spec.type === 'bool')) {
    // An expression or $VAR: edited as text.
    const text = input('text', { value });
    text.addEventListener('change', () => commit(text.value));
    return [text];
  }
  if (isNumber) {
    const { lo, hi, step } = sliderRange(spec, value);
    const slider = input('range', { min: lo, max: hi, step, value });
    const number = input('number', { value, step: spec.type === 'int' ? 1 : 'any' });
    const parse = (text) => (spec.type === 'int' ? parseInt(text, 10) : parseFloat(text));
    slider.addEventListener('input', () => { number.value = slider.value; });
    slider.addEventListener('change', () => commit(parse(slider.value)));
    number.addEventListener('change', () => {
      const parsed = parse(number.value);
      commit(Number.isNaN(parsed) ? number.value : parsed);
    });
    return [slider, number];
  }
  if (spec.type === 'enum') {
    const select = input('select');
    for (const choice of spec.choices) select.append(new Option(choice, choice, false, choice === value));
    select.addEventListener('change', () => commit(select.value));
    return [select];
  }
  if (spec.type === 'bool') {
    const box = input('checkbox', { checked: !!value });
    box.addEventListener('change', () => commit(box.checked));
    return [box];
  }
  if (spec.type in kVectorSize) {
    const span = document.createElement('span');
    span.className = 'vector';
    const parts = [];
    for (let i = 0; i < kVectorSize[spec.type]; ++i) {
      const part = input('number', { value: Array.isArray(value) ? value[i] : '', step: spec.type === 'int2' ? 1 : 'any' });
      part.addEventListener('change', () => commit(parts.map((p) => (p.value === '' ? p.value : Number(p.value)))));
      parts.push(part);
      span.append(part);
    }
    return [span];
  }
  const text = input('text', { value: value ?? '' });
  text.addEventListener('change', () => commit(text.value));
  return [text];
}

// `cookError` ({node, param, message} or null): the last cook's failure, shown at its parameter, or
// at the head of the panel when no one parameter is to blame, while its node is the one drawn.
export function drawParams(container, title, node, nodeSpec, onEdit, cookError = null) {
  container.replaceChildren();
  title.textContent = node ? `${node.name} (${node.type})` : 'parameters';
  if (!node || !nodeSpec) return;
  title.title = nodeSpec.doc;
  const ownError = cookError && cookError.node === node.name ? cookError : null;
  if (ownError && !nodeSpec.params.some((spec) => spec.name === ownError.param)) {
    const head = document.createElement('div');
    head.className = 'error cook-error';
    head.textContent = ownError.message;
    container.append(head);
  }
  for (const spec of nodeSpec.params) {
    const value = spec.name in node.params ? node.params[spec.name] : spec.default;
    const row = document.createElement('div');
    row.className = 'param';
    row.dataset.param = spec.name;
    row.title = tooltip(spec);
    const label = document.createElement('label');
    label.textContent = spec.name + ' ';
    if (spec.units) {
      const units = document.createElement('span');
      units.className = 'units';
      units.textContent = spec.units;
      label.append(units);
    }
    const error = document.createElement('div');
    error.className = 'error';
    const commit = async (newValue) => {
      const message = await onEdit(spec.name, newValue);
      error.textContent = message || '';
      row.classList.toggle('has-error', !!message);
    };
    if (ownError && ownError.param === spec.name) {
      error.textContent = ownError.message;
      error.classList.add('cook-error');
      row.classList.add('has-error');
    }
    row.append(label, ...field(spec, value, commit), error);
    container.append(row);
  }
}
