// static/js/api.js: the API client: fetch with the API key (kept in this browser only and sent
// as a bearer token when the server requires one), JSON bodies, error messages.
export const KEY_STORE = "drilldyn.apikey";
export function apiKey() { try { return localStorage.getItem(KEY_STORE) || ""; } catch (e) { return ""; } }
export function withKey(opts) {
  const o = Object.assign({}, opts || {});
  const k = apiKey();
  if (k) o.headers = Object.assign({}, o.headers || {}, { Authorization: "Bearer " + k });
  return o;
}
export const api = (path, opts) => fetch(path, withKey(opts)).then(async (r) => {
  const text = await r.text();
  let body = null;
  try { body = text ? JSON.parse(text) : null; } catch (e) { body = text; }
  return { status: r.status, body };
});
export function errorText(r) {
  const e = r.body && r.body.error;
  if (!e) return "HTTP " + r.status;
  return e.message + (e.path ? " (" + e.path + ")" : "");
}
