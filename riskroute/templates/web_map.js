// riskroute map.html: draws the run's data (the JSON in #riskroute-data) with Leaflet.
// Strings from the config and the route file are shown with textContent, never as markup.
(function () {
  "use strict";
  const data = JSON.parse(document.getElementById("riskroute-data").textContent);
  const map = L.map("map", { preferCanvas: true, zoomSnap: 0.25 });
  map.fitBounds(L.latLngBounds(data.graticule.extent));  // a view before any layer is added
  const el = (tag, cls, text) => {
    const node = document.createElement(tag);
    if (cls) node.className = cls;
    if (text !== undefined) node.textContent = text;
    return node;
  };
  // numbers as the summary prints them: 3 significant digits, exponents for small and large
  const fmt = (v, digits) => {
    if (v === null || v === undefined) return "n/a";
    const x = Number(v);
    const d = digits || 3;
    return x !== 0 && (Math.abs(x) < 1e-3 || Math.abs(x) >= 1e6)
      ? x.toExponential(d - 1).replace(/e([+-])(\d)$/, "e$10$2")  // 1.67e-07, as Python
      : String(Number(x.toPrecision(d)));
  };
  const panel = (position, build) => {
    const control = L.control({ position: position });
    control.onAdd = () => {
      const div = el("div", "rr-panel");
      build(div);
      L.DomEvent.disableClickPropagation(div);
      return div;
    };
    return control.addTo(map);
  };

  // graticule: lon/lat lines, labelled where they leave the view (south and west edges)
  const grid = L.layerGroup();
  const labels = L.layerGroup();
  const g = data.graticule;
  const [[s, w], [n, e]] = g.extent;
  const gridLine = { color: "#999", weight: 0.6, interactive: false };
  g.meridians.forEach((lon) => L.polyline([[s, lon], [n, lon]], gridLine).addTo(grid));
  g.parallels.forEach((lat) => L.polyline([[lat, w], [lat, e]], gridLine).addTo(grid));
  labels.addTo(grid);
  const label = (latlng, text, direction) =>
    L.tooltip({ permanent: true, direction: direction, className: "rr-grid-label" })
      .setLatLng(latlng).setContent(text).addTo(labels);
  const relabel = () => {
    labels.clearLayers();
    const view = map.getBounds();
    const south = view.getSouth() + 0.04 * (view.getNorth() - view.getSouth());
    const west = view.getWest() + 0.01 * (view.getEast() - view.getWest());
    g.meridians.filter((lon) => lon > view.getWest() && lon < view.getEast())
      .forEach((lon) => label([south, lon], lon.toFixed(g.digits) + "°", "top"));
    g.parallels.filter((lat) => lat > view.getSouth() && lat < view.getNorth())
      .forEach((lat) => label([lat, west], lat.toFixed(g.digits) + "°", "right"));
  };
  map.on("moveend", relabel);
  grid.addTo(map);

  // raster overlays
  const overlays = { "lon/lat graticule": grid };
  // the basemap's tiles, only when a tile source is configured (else the page asks no server);
  // Leaflet shows an attribution as markup: the text is escaped first
  if (data.tiles) {
    const escape = (t) => String(t).replace(/[&<>"']/g, (c) => "&#" + c.charCodeAt(0) + ";");
    overlays["basemap tiles"] = L.tileLayer(data.tiles.url, {
      attribution: escape(data.tiles.attribution),
      maxZoom: 22,
      maxNativeZoom: data.tiles.max_zoom,
      zIndex: 0,
    }).addTo(map);
  }
  const images = {};
  Object.entries(data.overlays).forEach(([name, o]) => {
    images[name] = L.imageOverlay(o.image, o.bounds, { opacity: 1, interactive: false });
    overlays[name] = images[name];
  });

  // lines a map or plan page draws (the route, the planned route, A–B, no-fly outlines)
  const lines = {};
  (data.lines || []).forEach((l) => {
    lines[l.name] = L.polyline(l.latlngs, { color: l.colour, weight: 2.5, dashArray: l.dash });
    overlays[l.name] = lines[l.name].addTo(map);
  });

  // SORA volumes, outermost first so that the inner bands lie on top
  const bandStyle = {
    adjacent_area: { color: "#7a5195", fillOpacity: 0.05, dashArray: "6 4" },
    ground_risk_buffer: { color: "#ef5675", fillOpacity: 0.12 },
    contingency_volume: { color: "#ffa600", fillOpacity: 0.15 },
    flight_geography: { color: "#2f9e44", fillOpacity: 0.2 },
  };
  const volumes = {};
  if (data.volumes) {
    ["adjacent_area", "ground_risk_buffer", "contingency_volume", "flight_geography"].forEach((band) => {
      const features = data.volumes.features.filter((f) => f.properties.band === band);
      if (!features.length) return;
      const label = "SORA " + band.replace(/_/g, " ");
      const layer = L.geoJSON(features, {
        style: Object.assign({ weight: 1.2 }, bandStyle[band]),
        // a fleet's page holds every route's volumes: the tooltip names the route
        onEachFeature: (f, l) => l.bindTooltip(f.properties.route ? label + ": " + f.properties.route : label, { sticky: true }),
      });
      volumes[band] = layer;
      overlays["SORA: " + band.replace(/_/g, " ")] = layer.addTo(map);
    });
  }

  // the route samples, coloured by their fatality rate: a run's one route, or a fleet's routes
  const popup = (p, r) => {
    const box = el("div", "rr-popup");
    box.appendChild(el("b", "", "sample " + (p.i + 1) + " of " + r.sample_count));
    const table = el("table");
    [
      ...(r.name ? [["route", r.name]] : []),
      ["position", "lon " + p.lon.toFixed(5) + ", lat " + p.lat.toFixed(5)],
      ["along the route", fmt(p.distance_m, 6) + " m"],
      ["height", fmt(p.altitude_m, 4) + " m"],
      ["speed", fmt(p.speed_mps, 4) + " m/s"],
      ["fatality rate", fmt(p.rate, 3) + " /h"],
      ["share of the flight's risk", fmt(100 * p.share, 3) + " %"],
      ...(r.fleet_share ? [["share of the fleet's risk", fmt(100 * p.share * r.fleet_share, 3) + " %"]] : []),
    ].forEach(([k, v]) => {
      const row = el("tr");
      row.appendChild(el("td", "", k));
      row.appendChild(el("td", "rr-value", v));
      table.appendChild(row);
    });
    box.appendChild(table);
    return box;
  };
  const routeData = data.routes || [{ name: null, samples: data.samples, sample_count: data.sample_count }];
  const routes = {};
  const routeMarkers = {};
  const markers = [];
  routeData.filter((r) => r.samples.length).forEach((r) => {
    const line = L.polyline(r.samples.map((p) => [p.lat, p.lon]), { color: "#555", weight: 1 });
    routeMarkers[r.name] = r.samples.map((p) =>
      L.circleMarker([p.lat, p.lon], {
        radius: 4, weight: 0.5, color: "#222", fillColor: p.colour, fillOpacity: 0.95,
      }).bindPopup(() => popup(p, r))
    );
    markers.push(...routeMarkers[r.name]);
    routes[r.name] = L.featureGroup([line, ...routeMarkers[r.name]]);
    overlays[r.name ? "route: " + r.name : "route samples (fatality rate)"] = routes[r.name].addTo(map);
  });
  const route = L.featureGroup(Object.values(routes));

  // hotspots: the segments with the largest shares of the risk (a fleet's: of its yearly risk)
  const hotspots = L.layerGroup(
    data.hotspots.map((h) =>
      L.circleMarker([h.lat, h.lon], { radius: 11, color: "#d00", weight: 2, fill: false })
        .bindTooltip(el("span", "", "hotspot " + h.rank + ": " + fmt(100 * h.share, 3) +
          " % of the " + (h.route ? "fleet's yearly risk, route " + h.route + ", " : "risk, ") +
          fmt(h.start_m, 5) + "–" + fmt(h.end_m, 5) + " m along the route"))
    )
  );
  if (data.hotspots.length) overlays["hotspots"] = hotspots.addTo(map);

  // the layers control shows its names as markup: route names (file names) escaped first
  const escape = (t) => String(t).replace(/[&<>"']/g, (c) => "&#" + c.charCodeAt(0) + ";");
  const named = Object.fromEntries(Object.entries(overlays).map(([k, v]) => [escape(k), v]));
  L.control.layers(null, named, { collapsed: false, position: "topright" }).addTo(map);
  panel("bottomleft", (div) => div.appendChild(el("div", "rr-north", "▲\nN"))).getContainer()
    .style.whiteSpace = "pre";
  L.control.scale({ metric: true, imperial: false, position: "bottomleft", maxWidth: 160 }).addTo(map);

  panel("bottomright", (div) => {
    div.appendChild(el("h1", "", data.name));
    const verdict = el("div");
    if (data.headline) {  // a fleet: its fatalities per year against its target
      verdict.appendChild(el("span", "", data.headline + (data.verdict ? " → " : "")));
      if (data.verdict) verdict.appendChild(el("span", "rr-verdict-" + data.verdict, data.verdict.toUpperCase()));
    } else if (data.verdict) {
      verdict.appendChild(el("span", "", fmt(data.fatalities_per_flight_hour, 3) +
        " fatalities per flight hour, target " + fmt(data.target, 3) + " → "));
      verdict.appendChild(el("span", "rr-verdict-" + data.verdict, data.verdict.toUpperCase()));
    } else {
      verdict.appendChild(el("span", "", "target " + fmt(data.target, 3) + " fatalities per flight hour"));
    }
    div.appendChild(verdict);
    if (data.legend.stops.length) div.appendChild(el("div", "", "fatality rate of a sample [1/h]:"));
    data.legend.stops.forEach(([value, colour], k) => {
      const row = el("div", "rr-legend-row");
      const swatch = el("span", "rr-swatch");
      swatch.style.background = colour;
      row.appendChild(swatch);
      row.appendChild(el("span", "", (k === 0 && data.legend.clipped ? "≤ " : "") + fmt(value, 3)));
      div.appendChild(row);
    });
    if (data.legend.stops.length) {
      const zero = el("div", "rr-legend-row");
      const grey = el("span", "rr-swatch");
      grey.style.background = "#bbbbbb";
      zero.appendChild(grey);
      zero.appendChild(el("span", "", "0 (nobody within reach)"));
      div.appendChild(zero);
    }
    Object.entries(data.overlays).forEach(([name, o]) => {
      div.appendChild(el("div", "", name + " (overlay, log scale): " + fmt(o.legend[0][0], 2) +
        " – " + fmt(o.legend[o.legend.length - 1][0], 2)));
    });
    if (data.sample_step > 1) {
      div.appendChild(el("div", "", "every " + data.sample_step + "th of " + data.sample_count +
        " samples shown"));
    }
    div.appendChild(el("div", "", data.tiles
      ? "Basemap tiles from " + data.tiles.attribution + " (loaded when online; the rest opens offline)."
      : "No basemap: this page opens offline."));
  });

  // the view: the route samples, else the lines and overlays of a map page
  let bounds = markers.length ? route.getBounds() : null;
  if (!bounds) {
    const parts = [...Object.values(lines).map((l) => l.getBounds()),
      ...Object.values(data.overlays).map((o) => L.latLngBounds(o.bounds))];
    parts.forEach((b) => { bounds = bounds ? bounds.extend(b) : b; });
  }
  // clear of the layers control and the legend panel on the right (at most half the map)
  const right = Math.max(0, ...Array.from(document.querySelectorAll(".leaflet-right .leaflet-control"),
    (c) => c.offsetWidth));
  map.fitBounds(bounds || L.latLngBounds(data.graticule.extent), {
    paddingTopLeft: [30, 30], paddingBottomRight: [Math.min(right + 20, map.getSize().x / 2), 30],
  });
  // overlays shown from the start (a map page's risk), once the map has its view
  (data.shown || []).forEach((name) => { if (images[name]) images[name].addTo(map); });
  window.riskroute = { map: map, data: data, route: route, markers: markers, lines: lines,
    routes: routes, routeMarkers: routeMarkers,
    hotspots: hotspots, volumes: volumes, overlays: images, layers: overlays };
})();
