// The network panel: the graph's nodes as boxes in rows by depth (inputs above), wires between
// them. Click selects a node; double-click displays it.
const kWidth = 112, kHeight = 22, kGapX = 12, kGapY = 26, kMargin = 8;
const svgNS = 'http://www.w3.org/2000/svg';

function levels(nodes) {
  const byName = new Map(nodes.map((n) => [n.name, n]));
  const level = new Map();
  const depth = (name, seen = new Set()) => {
    if (level.has(name)) return level.get(name);
    if (seen.has(name)) return 0;
    seen.add(name);
    const node = byName.get(name);
    const d = node.inputs.length ? 1 + Math.max(...node.inputs.map((i) => depth(i.from, seen))) : 0;
    level.set(name, d);
    return d;
  };
  nodes.forEach((n) => depth(n.name));
  return level;
}

export function drawNetwork(svg, graph, { selected, display, failed, onSelect, onDisplay }) {
  svg.replaceChildren();
  const level = levels(graph.nodes);
  const rows = [];
  const place = new Map();
  for (const node of graph.nodes) {
    const row = level.get(node.name);
    rows[row] = rows[row] || [];
    const column = rows[row].push(node.name) - 1;
    place.set(node.name, { x: kMargin + column * (kWidth + kGapX), y: kMargin + row * (kHeight + kGapY) });
  }
  const columns = Math.max(...rows.filter(Boolean).map((r) => r.length));
  svg.setAttribute('width', 2 * kMargin + columns * (kWidth + kGapX));
  svg.setAttribute('height', 2 * kMargin + rows.length * (kHeight + kGapY));
  for (const node of graph.nodes) {
    const to = place.get(node.name);
    for (const input of node.inputs) {
      const from = place.get(input.from);
      const path = document.createElementNS(svgNS, 'path');
      const x1 = from.x + kWidth / 2, y1 = from.y + kHeight, x2 = to.x + kWidth / 2, y2 = to.y;
      path.setAttribute('d', `M${x1},${y1} C${x1},${y1 + kGapY / 2} ${x2},${y2 - kGapY / 2} ${x2},${y2}`);
      path.setAttribute('class', 'wire');
      const title = document.createElementNS(svgNS, 'title');
      title.textContent = `${input.from} → ${node.name}.${input.port}`;
      path.append(title);
      svg.append(path);
    }
  }
  for (const node of graph.nodes) {
    const { x, y } = place.get(node.name);
    const group = document.createElementNS(svgNS, 'g');
    group.setAttribute('class', 'node' + (node.name === selected ? ' selected' : '') + (node.name === display ? ' display' : '') +
                                (node.is_output ? ' output' : '') + (node.name === failed ? ' failed' : ''));
    group.dataset.node = node.name;
    group.setAttribute('transform', `translate(${x},${y})`);
    const rect = document.createElementNS(svgNS, 'rect');
    rect.setAttribute('width', kWidth);
    rect.setAttribute('height', kHeight);
    const text = document.createElementNS(svgNS, 'text');
    text.setAttribute('x', 6);
    text.setAttribute('y', 15);
    text.textContent = node.name;
    const title = document.createElementNS(svgNS, 'title');
    title.textContent = `${node.name} (${node.type}) → ${node.output}`;
    group.append(rect, text, title);
    group.addEventListener('click', () => onSelect(node.name));
    group.addEventListener('dblclick', () => onDisplay(node.name));
    svg.append(group);
  }
}
