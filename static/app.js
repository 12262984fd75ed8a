// static/app.js: the drilldyn dashboard's entry. It only checks that the chart library loaded
// and starts the ES modules of static/js/ (main.js: units, model, params, plots, one module
// per result family, logs, history, API client); a dashboard that cannot draw says so in a
// banner rather than showing empty charts. No framework, no build step.
"use strict";

function staticBanner(why, what) {
  const b = document.getElementById("static-banner");
  if (!b || !b.hidden) return;
  b.textContent = "Charts are unavailable: " + why + " (" + (what || "the uPlot files of static/vendor/ are missing") + "). " +
    "Build with `make` or install with `make install`, then restart drilldyn.";
  b.hidden = false;
}

if (typeof uPlot === "undefined") staticBanner("the charting library did not load");
import("./js/main.js").then((m) => m.start(staticBanner)).catch((e) =>
  staticBanner("the dashboard's modules did not load", "static/js/ is missing or incomplete: " + e.message));
