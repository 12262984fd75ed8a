// static/js/views.js: the five views (drillstring, analysis, logs, batches, history) as WAI-ARIA tabs;
// a module that must refresh when its view is shown registers with onView.
import { $ } from "./dom.js";

export const VIEWS = ["model", "analysis", "logs", "batches", "history"];
const listeners = {};
export function onView(name, fn) { (listeners[name] = listeners[name] || []).push(fn); }
export function showView(name) {
  for (const v of VIEWS) {
    $("view-" + v).hidden = v !== name;
    $("tab-" + v).setAttribute("aria-selected", String(v === name));
  }
  for (const fn of listeners[name] || []) fn();
}
