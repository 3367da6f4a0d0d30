// The server's JSON API. The token comes from the page's URL and goes in a header; the page's
// own files ride on the cookie the server set when it served the page.
const token = new URLSearchParams(window.location.search).get('token') || '';

export class ApiError extends Error {
  constructor(status, body) {
    super(body.error || `HTTP ${status}`);
    this.status = status;
    this.body = body;
  }
}

async function call(method, path, body) {
  const response = await fetch(path, {
    method,
    headers: { 'X-Scatree-Token': token, 'Content-Type': 'application/json' },
    body: body === undefined ? undefined : JSON.stringify(body),
  });
  const answer = await response.json();
  if (!response.ok) throw new ApiError(response.status, answer);
  return answer;
}

export const getGraph = () => call('GET', '/api/graph');
export const setParam = (node, param, value) => call('POST', '/api/set', { node, param, value });
export const cook = (node, frame, points, boundsOf) => call('POST', '/api/cook', { node, frame, points, bounds_of: boundsOf });
export const save = () => call('POST', '/api/save', {});
export const saveAs = (path) => call('POST', '/api/save', { path });
export const render = (node, frame) => call('POST', '/api/render', { node, frame });
export const randomize = () => call('POST', '/api/random', {});
export const open = (id) => call('POST', '/api/open', { id });
