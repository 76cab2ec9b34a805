"""The live page itself: one HTML document with its style and script inline (nothing is
fetched from the internet), drawing whatever panels ``/state`` lists."""

from __future__ import annotations

import html

_PAGE = """<!doctype html>
<html lang="en">
<head>
<meta charset="utf-8">
<meta name="viewport" content="width=device-width, initial-scale=1">
<title>__TITLE__</title>
<style>
  body { font-family: system-ui, sans-serif; margin: 0; background: #1e1f22; color: #e6e6e6; }
  header { padding: 8px 16px; background: #2b2d31; display: flex; gap: 16px;
           align-items: baseline; }
  header h1 { font-size: 18px; margin: 0; }
  #status { font-size: 13px; color: #9aa0a6; }
  main { display: grid; grid-template-columns: repeat(auto-fill, minmax(320px, 1fr));
         gap: 12px; padding: 12px; }
  section { background: #2b2d31; border-radius: 6px; padding: 10px 12px; }
  section.image { grid-column: span 2; }
  section h2 { font-size: 14px; margin: 0 0 8px 0; color: #c9d1d9; }
  img { max-width: 100%; display: block; image-rendering: auto; }
  .bar { display: grid; grid-template-columns: 48px 1fr 70px; gap: 8px; align-items: center;
         margin: 4px 0; font-size: 13px; }
  .track { background: #3c3f45; height: 14px; border-radius: 3px; overflow: hidden; }
  .fill { background: #d29922; height: 100%; width: 0%; }
  .fill.full { background: #3fb950; }
  table { border-collapse: collapse; font-size: 13px; width: 100%; }
  td { padding: 2px 6px; border-bottom: 1px solid #3c3f45; }
  td:first-child { color: #9aa0a6; }
  ul { margin: 0; padding-left: 18px; font-size: 13px; }
  button { background: #3c3f45; color: #e6e6e6; border: 1px solid #5a5e66; border-radius: 4px;
           padding: 6px 12px; margin: 2px; font-size: 13px; cursor: pointer; }
  button:hover { background: #4a4e55; }
</style>
</head>
<body>
<header><h1>__TITLE__</h1><span id="status">connecting...</span></header>
<main id="panels"></main>
<script>
"use strict";
const POLL_MS = __POLL__;
const shown = {};  // name -> {version, element}

function box(p) {
  const s = document.createElement("section");
  s.className = p.kind;
  s.id = "panel-" + p.name;
  s.dataset.kind = p.kind;
  const h = document.createElement("h2");
  h.textContent = p.title;
  s.appendChild(h);
  const body = document.createElement("div");
  body.className = "body";
  s.appendChild(body);
  document.getElementById("panels").appendChild(s);
  return s;
}

function draw(p, s) {
  const body = s.querySelector(".body");
  if (p.kind === "image") {
    let img = body.querySelector("img");
    if (!img) { img = document.createElement("img"); img.alt = p.title; body.appendChild(img); }
    img.src = "/image/" + p.name + "?v=" + p.version;
    img.dataset.version = p.version;
  } else if (p.kind === "bars") {
    body.textContent = "";
    for (const b of p.data || []) {
      const row = document.createElement("div");
      row.className = "bar";
      row.dataset.label = b.label;
      const label = document.createElement("span"); label.textContent = b.label;
      const track = document.createElement("div"); track.className = "track";
      const fill = document.createElement("div");
      fill.className = "fill" + (b.value >= 1 ? " full" : "");
      fill.style.width = (100 * b.value).toFixed(1) + "%";
      fill.dataset.value = b.value;
      track.appendChild(fill);
      const text = document.createElement("span"); text.textContent = b.text;
      row.append(label, track, text);
      body.appendChild(row);
    }
  } else if (p.kind === "values") {
    body.textContent = "";
    const t = document.createElement("table");
    for (const [k, v] of p.data || []) {
      const tr = t.insertRow();
      tr.insertCell().textContent = k;
      tr.insertCell().textContent = v;
    }
    body.appendChild(t);
  } else if (p.kind === "lines") {
    body.textContent = "";
    const ul = document.createElement("ul");
    for (const line of p.data || []) {
      const li = document.createElement("li");
      li.textContent = line;
      ul.appendChild(li);
    }
    body.appendChild(ul);
  } else if (p.kind === "buttons") {
    if (!body.childElementCount) {
      for (const b of p.data || []) {
        const button = document.createElement("button");
        button.textContent = b.label;
        button.dataset.action = b.action;
        button.onclick = () => fetch("/action/" + b.action, {method: "POST"});
        body.appendChild(button);
      }
    }
  }
}

async function poll() {
  try {
    const r = await fetch("/state", {cache: "no-store"});
    const state = await r.json();
    for (const p of state.panels) {
      let entry = shown[p.name];
      if (!entry) { entry = shown[p.name] = {version: -1, element: box(p)}; }
      if (entry.version !== p.version) { draw(p, entry.element); entry.version = p.version; }
    }
    document.getElementById("status").textContent = "live";
  } catch (e) {
    document.getElementById("status").textContent = "not connected (has the command ended?)";
  }
  setTimeout(poll, POLL_MS);
}
poll();
</script>
</body>
</html>
"""


def render_page(title: str, poll_ms: int) -> str:
    """The page's HTML for ``title``, polling every ``poll_ms`` [ms]."""
    return _PAGE.replace("__TITLE__", html.escape(title)).replace("__POLL__", str(int(poll_ms)))
