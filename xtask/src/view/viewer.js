// The renderer and the controls of `cargo xtask view`: a Canvas-2D drawing of the vehicle with
// an orthographic camera and depth-sorted polygons and lines (plates, beams, appendages from
// modal data), the mode animation and the playback of the closed-loop motion. Every number it draws comes from the JSON document #data written by the
// generator; this script only places, interpolates and colours them.
"use strict";
(function () {
  const data = JSON.parse(document.getElementById("data").textContent);
  const spec = data.spec;
  const reach = spec.reach;
  const QUANTUM = 999;
  const TAU = 2 * Math.PI;

  // Vectors and matrices (3x3 as rows).
  const add = (a, b) => [a[0] + b[0], a[1] + b[1], a[2] + b[2]];
  const sub = (a, b) => [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
  const mul = (a, s) => [a[0] * s, a[1] * s, a[2] * s];
  const dot = (a, b) => a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
  const cross = (a, b) => [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
  const length = (a) => Math.sqrt(dot(a, a));
  const apply = (m, v) => [dot(m[0], v), dot(m[1], v), dot(m[2], v)];
  const IDENTITY = [[1, 0, 0], [0, 1, 0], [0, 0, 1]];
  const vector = (v) => "(" + v.map((x) => number(x, 4)).join(", ") + ")";

  // The rotation exp([theta]x) (Rodrigues), theta in radians.
  function rotation(theta) {
    const angle = length(theta);
    if (angle < 1e-12) { return IDENTITY; }
    const k = mul(theta, 1 / angle);
    const c = Math.cos(angle), s = Math.sin(angle), v = 1 - c;
    return [
      [c + k[0] * k[0] * v, k[0] * k[1] * v - k[2] * s, k[0] * k[2] * v + k[1] * s],
      [k[1] * k[0] * v + k[2] * s, c + k[1] * k[1] * v, k[1] * k[2] * v - k[0] * s],
      [k[2] * k[0] * v - k[1] * s, k[2] * k[1] * v + k[0] * s, c + k[2] * k[2] * v],
    ];
  }

  // The plates in body coordinates: r0(x) = R_p (d_p + (x1, x2, 0)), normal n_p = R_p e3.
  const plates = spec.plates.map(function (p, index) {
    const R = p.rotation;
    const [c1, c2] = p.cells;
    const [l1, l2] = p.size;
    const local = (x1, x2) => apply(R, [p.offset[0] + x1, p.offset[1] + x2, p.offset[2]]);
    const nodes = [];
    for (let i = 0; i <= c1; i++) {
      for (let j = 0; j <= c2; j++) { nodes.push(local(l1 * i / c1, l2 * j / c2)); }
    }
    const node = (i, j) => i * (c2 + 1) + j;
    const edgeNodes = [
      Array.from({ length: c2 + 1 }, (_, j) => node(0, j)),  // x0: x1 = 0
      Array.from({ length: c1 + 1 }, (_, i) => node(i, 0)),  // y0: x2 = 0
      Array.from({ length: c2 + 1 }, (_, j) => node(c1, j)), // x1: x1 = l1
      Array.from({ length: c1 + 1 }, (_, i) => node(i, c2)), // y1: x2 = l2
    ];
    const middle = [l1 / 2, l2 / 2];
    const edgeMiddles = [[0, l2 / 2], [l1 / 2, 0], [l1, l2 / 2], [l1 / 2, l2]];
    // Letters sit just outside each edge, in the plate's plane.
    const letterAt = edgeMiddles.map(function (m) {
      const out = [m[0] - middle[0], m[1] - middle[1]];
      const n = Math.hypot(out[0], out[1]);
      const gap = 0.07 * reach;
      return local(m[0] + out[0] / n * gap, m[1] + out[1] / n * gap);
    });
    return {
      index, spec: p, nodes, node, edgeNodes, letterAt,
      centreNode: node(Math.round(c1 / 2), Math.round(c2 / 2)),
      normal: [R[0][2], R[1][2], R[2][2]],
      colour: p.colour,
      description: p.name + ": plate " + p.size[0] + " x " + p.size[1] + ", edges x0 y0 x1 y1 = " +
        p.edges + " (C clamped, S simply supported, F free), " + p.modes[0] + " x " + p.modes[1] +
        " " + p.basis + " modes, det R = " + (p.determinant < 0 ? "-1 (a reflected frame)" : "+1"),
    };
  });

  // The beams in body coordinates: r0(s) = r_b + s e'_1 at nodes s = k l / (nodes - 1),
  // deflected by w_2 e'_2 + w_3 e'_3 (e'_j the columns of R_b).
  const beams = (spec.beams || []).map(function (b, index) {
    const R = b.rotation;
    const axis = (j) => [R[0][j], R[1][j], R[2][j]];
    const e1 = axis(0);
    const nodes = Array.from({ length: b.nodes }, (_, k) => add(b.root, mul(e1, b.length * k / (b.nodes - 1))));
    return {
      index, spec: b, nodes, e1, e2: axis(1), e3: axis(2),
      colour: b.colour,
      description: b.name + ": beam of length " + b.length + " from r = " + vector(b.root) + " along e'1 = " +
        vector(e1) + ", " + b.modes[0] + " + " + b.modes[1] + " clamped-free modes (deflection along e'2, e'3), " +
        (b.tip ? "tip body m_t = " + b.tip.mass + ", j_t = " + b.tip.inertia : "no tip body") +
        ", det R = " + (b.determinant < 0 ? "-1 (a reflected frame)" : "+1"),
      tipDescription: b.tip ? b.name + ": tip body at s = l, m_t = " + b.tip.mass + ", j_t = " + b.tip.inertia : null,
    };
  });

  // The appendages from modal data in body coordinates: the interface point A, the FE frame's
  // axes (the columns of R, a mirrored frame as it is), the centre of mass c and the
  // covariance of the mass about c (the ellipsoid of gyration). The data give no mode shapes:
  // they move rigidly with the body, and their modal coordinates only name a displacement.
  const FE_AXES = ["x", "y", "z"];
  const modals = (spec.modals || []).map(function (a, index) {
    const R = a.rotation;
    const axes = [0, 1, 2].map((j) => [R[0][j], R[1][j], R[2][j]]);
    const about = a.name + ": modal data " + a.data + " (interface " + a.interface + ")";
    return {
      index, spec: a, axes,
      colour: a.colour,
      description: about + ", " + a.modes + " fixed-interface modes, attached at A = " + vector(a.attach) +
        ", FE frame det R = " + (a.determinant < 0 ? "-1 (a mirrored FE model)" : "+1") + "; mass m = " +
        number(a.mass, 4) + ", centre of mass c = " + vector(a.centre) + ", radius of gyration about c " +
        number(a.radius_of_gyration, 3) + "; rigid with the body: the data give no mode shapes, so its " +
        "elastic motion is not drawn",
      attachDescription: a.name + ": interface point A = " + vector(a.attach) + " (" + a.interface + ")",
      centreDescription: a.name + ": centre of mass c = " + vector(a.centre) + ", m = " + number(a.mass, 4),
      gyrationDescription: a.name + ": ellipsoid of gyration about c (semi-axes: the root-mean-square " +
        "distances of its mass from c along its principal axes; radius of gyration " +
        number(a.radius_of_gyration, 3) + ")",
      axisDescription: (j) => a.name + ": FE axis " + FE_AXES[j] + " = " + vector(axes[j]) + " at A (det R = " +
        (a.determinant < 0 ? "-1, mirrored)" : "+1)"),
    };
  });

  const AXIS_COLOURS = ["#d62728", "#2ca02c", "#222222"];
  const EDGE_STYLE = {
    C: { width: 4, dash: [], colour: "#111111", name: "clamped" },
    S: { width: 2, dash: [7, 4], colour: "#111111", name: "simply supported" },
    F: { width: 1, dash: [], colour: "#666666", name: "free" },
  };

  // State of the page.
  const DEFAULT_CAMERA = { azimuth: 30 * Math.PI / 180, elevation: 25 * Math.PI / 180, zoom: 1 };
  const state = {
    camera: Object.assign({}, DEFAULT_CAMERA),
    view: "geometry",   // "geometry", "mode" or "motion"
    mode: -1,           // index into data.modes.shown
    phase: 0,
    modePlaying: true,
    amplitude: 0.15,
    time: 0,
    motionPlaying: false,
    speed: 1,
    exaggeration: 0.15,
  };

  const canvas = document.getElementById("scene");
  const context = canvas.getContext("2d");
  let drawn = [];  // what the last frame drew, front last, for hovering

  function cameraFrame() {
    const { azimuth, elevation, zoom } = state.camera;
    const toward = [Math.cos(elevation) * Math.cos(azimuth), Math.cos(elevation) * Math.sin(azimuth), Math.sin(elevation)];
    const right = [-Math.sin(azimuth), Math.cos(azimuth), 0];
    const up = cross(toward, right);
    const scale = zoom * 0.5 * Math.min(canvas.width, canvas.height) / reach;
    return { toward, right, up, scale, centre: [canvas.width / 2, canvas.height / 2] };
  }

  // Screen position and depth (larger is nearer) of a point.
  function projector(frame) {
    return (p) => [frame.centre[0] + frame.scale * dot(p, frame.right),
      frame.centre[1] - frame.scale * dot(p, frame.up), dot(p, frame.toward)];
  }

  function hex(colour) {
    const v = parseInt(colour.slice(1), 16);
    return [(v >> 16) & 255, (v >> 8) & 255, v & 255];
  }
  function rgb(c) { return "rgb(" + c.map((x) => Math.round(Math.max(0, Math.min(255, x)))).join(",") + ")"; }
  // Deflection colours: blue (negative) through light grey to red (positive), in 2 x 64 steps
  // of u and 16 of the shade, each colour string made once.
  const colourCache = new Map();
  function deflectionColour(u, shade) {
    const t = Math.round(64 * Math.max(-1, Math.min(1, u)));
    const f = Math.round(16 * shade);
    const key = t * 64 + f;
    let colour = colourCache.get(key);
    if (colour === undefined) {
      const low = [59, 76, 192], mid = [221, 221, 221], high = [180, 4, 38];
      const end = t < 0 ? low : high;
      const a = Math.abs(t) / 64;
      colour = rgb([0, 1, 2].map((i) => (mid[i] + (end[i] - mid[i]) * a) * f / 16));
      colourCache.set(key, colour);
    }
    return colour;
  }
  // Cells are outlined in their own colour to hide the seams of anti-aliasing, unless there
  // are so many that the outlines would cost a smooth animation (N = 4096: 1024 cells).
  const OUTLINE_LIMIT = 600;
  const outlineCells = spec.plates.reduce((a, p) => a + p.cells[0] * p.cells[1], 0) <= OUTLINE_LIMIT;

  // The shown configuration: the attitude, every plate's deflection at its nodes (length) and
  // the colour value of each node (null: the plate's own colour).
  function configuration() {
    if (state.view === "mode" && state.mode >= 0) {
      const mode = data.modes.shown[state.mode];
      const c = Math.cos(TAU * state.phase), s = Math.sin(TAU * state.phase);
      const size = state.amplitude * reach;
      const theta = mode.theta.map((t) => size * (t[0] * c - t[1] * s));
      let largest = 0;
      const atPhase = (list) => list.map(function (d) {
        return d.re.map(function (re, i) {
          const im = d.im.length ? d.im[i] : 0;
          largest = Math.max(largest, Math.hypot(re, im));
          return (re * c - im * s) / QUANTUM;
        });
      });
      const values = atPhase(mode.deflections);
      const beamValues = atPhase(mode.beams || []);
      const colourScale = largest > 0 ? QUANTUM / largest : 0;
      // The modal appendages' root-mean-square displacement at this phase (not drawn).
      const modalValues = atPhase(mode.modals || []);
      return {
        attitude: rotation(theta),
        deflections: values.map((v) => v.map((x) => x * size)),
        colours: values.map((v) => v.map((x) => x * colourScale)),
        beams: beams.map((b) => beamValues[b.index].map((x) => x * size)),
        modals: modals.map((a) => size * Math.sqrt(modalValues[a.index].reduce((t, x) => t + x * x, 0))),
      };
    }
    if (state.view === "motion" && data.motion) {
      const m = data.motion;
      const times = m.times;
      let i = 0;
      while (i + 1 < times.length - 1 && times[i + 1] <= state.time) { i++; }
      const j = Math.min(i + 1, times.length - 1);
      const span = times[j] - times[i];
      const f = span > 0 ? Math.max(0, Math.min(1, (state.time - times[i]) / span)) : 0;
      const g = m.attitudes[i].map((x, k) => x + f * (m.attitudes[j][k] - x));
      const size = state.exaggeration * reach;
      const between = (list) => list[i].map((w, p) => w.map((x, n) => (x + f * (list[j][p][n] - x)) / QUANTUM));
      const values = between(m.deflections);
      const beamValues = m.beams ? between(m.beams) : [];
      return {
        attitude: [[g[0], g[1], g[2]], [g[3], g[4], g[5]], [g[6], g[7], g[8]]],
        deflections: values.map((v) => v.map((x) => x * size)),
        colours: values,
        beams: beams.map((b) => beamValues[b.index].map((x) => x * size)),
        modals: modals.map(() => null),
      };
    }
    return { attitude: IDENTITY, deflections: plates.map(() => null), colours: plates.map(() => null),
      beams: beams.map(() => null), modals: modals.map(() => null) };
  }

  let drawMilliseconds = 0;  // the duration of the last frame, for the smoothness check
  let lastBeams = { segments: 0, nodes: [] };  // the beams the last frame drew (canvas pixels)
  let lastModals = [];  // per modal appendage, A and c as the last frame drew them (canvas pixels)
  function draw() {
    const started = performance.now();
    const frame = cameraFrame();
    const project = projector(frame);
    const config = configuration();
    const G = config.attitude;
    const primitives = [];
    const labels = [];
    const shown = (r) => apply(G, r);

    // The body: a small cube at O (it has no shape in the model, only its inertia).
    const h = 0.08 * reach;
    const corners = [];
    for (const x of [-h, h]) { for (const y of [-h, h]) { for (const z of [-h, h]) { corners.push(shown([x, y, z])); } } }
    const faces = [[0, 1, 3, 2], [4, 5, 7, 6], [0, 1, 5, 4], [2, 3, 7, 6], [0, 2, 6, 4], [1, 3, 7, 5]];
    for (const f of faces) {
      const points = f.map((k) => project(corners[k]));
      primitives.push({ kind: "polygon", points, depth: points.reduce((a, p) => a + p[2], 0) / 4,
        fill: "rgb(200,200,200)", stroke: "rgb(120,120,120)", part: bodyDescription });
    }

    // The plates: mesh cells, edges, letters, normals.
    for (const plate of plates) {
      const w = config.deflections[plate.index];
      const u = config.colours[plate.index];
      const n = plate.normal;
      const position = plate.nodes.map((r, k) => shown(w ? add(r, mul(n, w[k])) : r));
      const screen = position.map(project);
      const shownNormal = shown(n);
      const base = hex(plate.colour);
      const baseColours = Array.from({ length: 17 }, (_, f) => rgb(base.map((x) => x * f / 16)));
      const [c1, c2] = plate.spec.cells;
      for (let i = 0; i < c1; i++) {
        for (let j = 0; j < c2; j++) {
          const ks = [plate.node(i, j), plate.node(i + 1, j), plate.node(i + 1, j + 1), plate.node(i, j + 1)];
          const points = ks.map((k) => screen[k]);
          const cellNormal = cross(sub(position[ks[1]], position[ks[0]]), sub(position[ks[3]], position[ks[0]]));
          const facing = Math.abs(dot(cellNormal, frame.toward)) / (length(cellNormal) || 1);
          const shade = 0.72 + 0.28 * facing;
          const fill = u ? deflectionColour((u[ks[0]] + u[ks[1]] + u[ks[2]] + u[ks[3]]) / 4, 0.85 + 0.15 * facing)
            : baseColours[Math.round(16 * shade)];
          primitives.push({ kind: "polygon", points, depth: (points[0][2] + points[1][2] + points[2][2] + points[3][2]) / 4,
            fill, stroke: outlineCells ? fill : null, part: plate.description });
        }
      }
      plate.spec.edges.split("").forEach(function (letter, e) {
        const style = EDGE_STYLE[letter];
        const points = plate.edgeNodes[e].map((k) => screen[k]);
        const edgeName = ["x0 (x1 = 0)", "y0 (x2 = 0)", "x1 (x1 = l1)", "y1 (x2 = l2)"][e];
        primitives.push({ kind: "line", points, depth: points.reduce((a, p) => a + p[2], 0) / points.length + 1e-6,
          colour: style.colour, width: style.width, dash: style.dash,
          part: plate.spec.name + ": edge " + edgeName + ", " + style.name + " (" + letter + ")" });
        const at = project(shown(plate.letterAt[e]));
        labels.push({ at, text: letter, colour: style.colour, font: "bold 13px sans-serif" });
      });
      const foot = position[plate.centreNode];
      const tip = add(foot, mul(shownNormal, 0.22 * reach));
      const points = [project(foot), project(tip)];
      primitives.push({ kind: "arrow", points, depth: (points[0][2] + points[1][2]) / 2, colour: plate.colour,
        width: 2, part: "normal n = R_p e3 of " + plate.spec.name });
      labels.push({ at: points[1], text: "n", colour: "#333", font: "italic 12px serif" });
    }

    // The beams: a thick polyline from the root to the tip, a disc for a tip body, the name
    // beyond the tip.
    const beamNodes = [];
    let beamSegments = 0;
    for (const beam of beams) {
      const w = config.beams[beam.index];
      const n = beam.nodes.length;
      const position = beam.nodes.map((r, k) => shown(w ? add(r, add(mul(beam.e2, w[k]), mul(beam.e3, w[n + k]))) : r));
      const screen = position.map(project);
      for (let k = 0; k + 1 < n; k++) {
        const points = [screen[k], screen[k + 1]];
        primitives.push({ kind: "line", points, depth: (points[0][2] + points[1][2]) / 2 + 2e-6, colour: beam.colour,
          width: 4, cap: "round", part: beam.description });
        beamSegments++;
      }
      const tip = screen[n - 1];
      if (beam.tipDescription) {
        primitives.push({ kind: "disc", points: [tip], radius: 6, depth: tip[2] + 3e-6, fill: beam.colour,
          stroke: "#222222", part: beam.tipDescription });
      }
      // The name beyond the tip along e'1, at least 22 pixels from it on the screen.
      const beyond = project(add(position[n - 1], mul(shown(beam.e1), 0.09 * reach)));
      const away = [beyond[0] - tip[0], beyond[1] - tip[1]];
      const gap = Math.hypot(away[0], away[1]);
      const u = gap > 1e-6 ? [away[0] / gap, away[1] / gap] : [0, 1];
      const at = [tip[0] + Math.max(gap, 22) * u[0], tip[1] + Math.max(gap, 22) * u[1], tip[2]];
      labels.push({ at, text: beam.spec.name, colour: beam.colour, font: "bold 12px sans-serif" });
      beamNodes.push(screen.map((p) => [p[0], p[1]]));
    }

    // The appendages from modal data, rigid with the body: the ellipsoid of gyration about c,
    // the line from A to c, a disc at c, the FE axes at A and a square marker at A on top of
    // its own parts, the name beyond c.
    const modalPoints = [];
    for (const a of modals) {
      const attach = shown(a.spec.attach);
      const centre = shown(a.spec.centre);
      const pa = project(attach), pc = project(centre);
      // The ellipsoid's outline: the projection of the covariance S' = G S G^T onto the screen
      // axes (x right, y down), its eigenvalues the squared semi-axes of the ellipse.
      const S = a.spec.gyration;
      const turned = [0, 1, 2].map((i) => [0, 1, 2].map((j) => dot(G[i], apply(S, G[j]))));
      const u = frame.right, v = mul(frame.up, -1);
      const su = apply(turned, u), sv = apply(turned, v);
      const sxx = dot(u, su), sxy = dot(u, sv), syy = dot(v, sv);
      const mean = (sxx + syy) / 2, spread = Math.hypot((sxx - syy) / 2, sxy);
      const radii = [mean + spread, mean - spread].map((l) => frame.scale * Math.sqrt(Math.max(0, l)));
      if (radii[0] >= 1) {
        primitives.push({ kind: "ellipse", points: [pc], radii: [radii[0], Math.max(radii[1], 1)],
          angle: 0.5 * Math.atan2(2 * sxy, sxx - syy), depth: pc[2] - 1e-6, fill: a.colour, alpha: 0.12,
          stroke: a.colour, part: a.gyrationDescription });
      }
      const displacement = config.modals[a.index];
      const elastic = displacement === null ? "" : "; in this mode its modal coordinates displace its mass by " +
        number(displacement, 3) + " (root-mean-square, at this phase), not drawn: the data give no mode shapes";
      const line = { kind: "line", points: [pa, pc], depth: (pa[2] + pc[2]) / 2 + 2e-6, colour: a.colour, width: 2.5,
        cap: "round", part: a.description + elastic };
      primitives.push(line);
      primitives.push({ kind: "disc", points: [pc], radius: 6, depth: pc[2] + 3e-6, fill: a.colour, stroke: "#222222",
        part: a.centreDescription + elastic });
      let front = line.depth;
      a.axes.forEach(function (axis, j) {
        const tip = project(add(attach, mul(apply(G, axis), 0.15 * reach)));
        const arrow = { kind: "arrow", points: [pa, tip], depth: (pa[2] + tip[2]) / 2 + 2e-6, colour: AXIS_COLOURS[j],
          width: 1.5, part: a.axisDescription(j) };
        primitives.push(arrow);
        front = Math.max(front, arrow.depth);
        labels.push({ at: tip, text: FE_AXES[j], colour: AXIS_COLOURS[j], font: "italic 11px sans-serif", offset: [5, -5] });
      });
      const h = 5;
      primitives.push({ kind: "polygon", points: [[pa[0] - h, pa[1] - h], [pa[0] + h, pa[1] - h], [pa[0] + h, pa[1] + h],
        [pa[0] - h, pa[1] + h]], depth: front + 1e-6, fill: a.colour, stroke: "#222222", part: a.attachDescription });
      // The name beside c, across the line from A (which the ellipsoid often follows), on its
      // right-hand side on the screen; to the right when c is at A.
      const away = [pc[0] - pa[0], pc[1] - pa[1]];
      const gap = Math.hypot(away[0], away[1]);
      let side = gap > 1e-6 ? [-away[1] / gap, away[0] / gap] : [1, 0];
      if (side[0] < 0) { side = [-side[0], -side[1]]; }
      const beside = 12 + 3.5 * a.spec.name.length;
      labels.push({ at: [pc[0] + beside * side[0], pc[1] + beside * side[1], pc[2]], text: a.spec.name,
        colour: a.colour, font: "bold 12px sans-serif" });
      modalPoints.push({ attach: [pa[0], pa[1]], centre: [pc[0], pc[1]] });
    }

    // The body frame.
    const origin = project(shown([0, 0, 0]));
    for (let i = 0; i < 3; i++) {
      const e = [0, 0, 0];
      e[i] = 0.5 * reach;
      const tip = project(shown(e));
      primitives.push({ kind: "arrow", points: [origin, tip], depth: (origin[2] + tip[2]) / 2, colour: AXIS_COLOURS[i],
        width: 2.5, part: "body axis e" + (i + 1) + " (principal axis, I" + (i + 1) + " = " + spec.inertia[i] + ")" });
      labels.push({ at: tip, text: "e" + (i + 1), colour: AXIS_COLOURS[i], font: "bold 14px sans-serif" });
    }
    labels.push({ at: origin, text: "O", colour: "#000", font: "bold 13px sans-serif", offset: [-14, 14] });

    primitives.sort((a, b) => a.depth - b.depth);
    context.setTransform(1, 0, 0, 1, 0, 0);
    context.fillStyle = "#ffffff";
    context.fillRect(0, 0, canvas.width, canvas.height);
    context.lineJoin = "round";
    for (const p of primitives) {
      context.beginPath();
      if (p.kind === "ellipse") {
        context.ellipse(p.points[0][0], p.points[0][1], p.radii[0], p.radii[1], p.angle, 0, TAU);
        context.globalAlpha = p.alpha;
        context.fillStyle = p.fill;
        context.fill();
        context.globalAlpha = 1;
        context.setLineDash([5, 4]);
        context.lineWidth = 1;
        context.strokeStyle = p.stroke;
        context.stroke();
        continue;
      }
      if (p.kind === "disc") {
        context.arc(p.points[0][0], p.points[0][1], p.radius, 0, TAU);
        context.fillStyle = p.fill;
        context.fill();
        context.setLineDash([]);
        context.lineWidth = 1.2;
        context.strokeStyle = p.stroke;
        context.stroke();
        continue;
      }
      context.moveTo(p.points[0][0], p.points[0][1]);
      for (let k = 1; k < p.points.length; k++) { context.lineTo(p.points[k][0], p.points[k][1]); }
      if (p.kind === "polygon") {
        context.closePath();
        context.fillStyle = p.fill;
        context.fill();
        if (p.stroke) {
          context.setLineDash([]);
          context.lineWidth = 0.8;
          context.strokeStyle = p.stroke;
          context.stroke();
        }
      } else {
        context.setLineDash(p.dash || []);
        context.lineCap = p.cap || "butt";
        context.lineWidth = p.width;
        context.strokeStyle = p.colour;
        context.stroke();
        if (p.kind === "arrow") { arrowHead(p.points[0], p.points[1], p.colour); }
      }
    }
    context.setLineDash([]);
    context.textAlign = "center";
    context.textBaseline = "middle";
    for (const l of labels) {
      const offset = l.offset || [0, 0];
      context.font = l.font;
      context.fillStyle = "rgba(255,255,255,0.75)";
      const width = context.measureText(l.text).width;
      context.fillRect(l.at[0] + offset[0] - width / 2 - 2, l.at[1] + offset[1] - 8, width + 4, 16);
      context.fillStyle = l.colour;
      context.fillText(l.text, l.at[0] + offset[0], l.at[1] + offset[1]);
    }
    context.lineCap = "butt";
    drawn = primitives;
    lastBeams = { segments: beamSegments, nodes: beamNodes };
    lastModals = modalPoints;
    document.getElementById("view-state").textContent = viewText();
    drawMilliseconds = performance.now() - started;
  }

  function arrowHead(from, to, colour) {
    const d = [to[0] - from[0], to[1] - from[1]];
    const n = Math.hypot(d[0], d[1]);
    if (n < 1) { return; }
    const u = [d[0] / n, d[1] / n];
    const size = 8;
    context.beginPath();
    context.moveTo(to[0], to[1]);
    context.lineTo(to[0] - size * u[0] + 0.5 * size * u[1], to[1] - size * u[1] - 0.5 * size * u[0]);
    context.lineTo(to[0] - size * u[0] - 0.5 * size * u[1], to[1] - size * u[1] + 0.5 * size * u[0]);
    context.closePath();
    context.fillStyle = colour;
    context.fill();
  }

  const bodyDescription = "body: rigid carrier, centre of mass O, principal inertia I = diag(" +
    spec.inertia.join(", ") + ") (drawn as a small cube)";

  function viewText() {
    if (state.view === "mode" && state.mode >= 0) {
      const m = data.modes.shown[state.mode];
      return "mode " + m.number + ", phase " + state.phase.toFixed(2);
    }
    if (state.view === "motion") { return "motion, t = " + state.time.toFixed(2) + " s"; }
    return "undeformed";
  }

  // Number formatting of the lists.
  function number(x, digits) {
    if (x === 0) { return "0"; }
    const a = Math.abs(x);
    return a >= 1e-3 && a < 1e5 ? x.toPrecision(digits).replace(/\.?0+$/, "") : x.toExponential(digits - 1);
  }
  // An imaginary part below 1e-9 of the eigenvalue's size is rounding: the eigenvalue is real.
  const isReal = (m) => Math.abs(m.im) <= 1e-9 * Math.max(1e-300, Math.abs(m.re));
  function eigenvalueText(m) {
    const re = m.status === "undamped" ? "0" : number(m.re, 4);
    if (isReal(m)) { return re; }
    return re + (m.im < 0 ? " - " : " + ") + number(Math.abs(m.im), 5) + "i";
  }

  function element(tag, text, className) {
    const e = document.createElement(tag);
    if (text !== undefined) { e.textContent = text; }
    if (className) { e.className = className; }
    return e;
  }

  // The header, the legend, the mode list.
  document.getElementById("title").textContent = "spec " + spec.name;
  document.getElementById("summary").textContent = spec.plates.length + " plate(s)" +
    (beams.length ? ", " + beams.length + " beam(s)" : "") +
    (modals.length ? ", " + modals.length + " appendage(s) from modal data" : "") + ", N = " + spec.modal +
    " modal coordinates, dim X = " + spec.dim + ", formulation " + spec.formulation + ", k = " + spec.k +
    ", alpha = (" + spec.alpha.join(", ") + "); body frame e1 e2 e3 at the centre O; lengths as in the spec.";
  const legend = document.getElementById("legend");
  function legendItem(colour, text) {
    const li = element("li");
    const swatch = element("span", undefined, "swatch");
    swatch.style.background = colour;
    li.appendChild(swatch);
    li.appendChild(document.createTextNode(text));
    legend.appendChild(li);
  }
  legendItem("rgb(200,200,200)", bodyDescription);
  AXIS_COLOURS.forEach((c, i) => legendItem(c, "body axis e" + (i + 1)));
  plates.forEach((p) => legendItem(p.colour, p.description));
  beams.forEach((b) => legendItem(b.colour, b.description));
  modals.forEach((a) => legendItem(a.colour, a.description));
  legendItem("#ffffff", "edges: C thick line, S dashed, F thin; n: the plate normal R_p e3; " +
    "deflection colours: blue negative, red positive (along n)");
  if (beams.length) {
    legendItem("#ffffff", "beams: a thick line from the root r_b along e'1 (in the beam's colour), a disc its " +
      "tip body; deflected by w_2 e'2 + w_3 e'3");
  }
  if (modals.length) {
    legendItem("#ffffff", "appendages from modal data: a square at the interface point A with the FE axes x y z " +
      "(red, green, black), a line to the centre of mass c (a disc) and the ellipsoid of gyration about c (dashed); " +
      "they move rigidly with the body: the data give no mode shapes, so their elastic motion is not drawn (a mode's " +
      "tooltip gives the displacement of their mass)");
  }

  const shownModes = data.modes.shown;
  document.getElementById("modes-note").textContent = shownModes.length === data.modes.total
    ? "all " + data.modes.total + " eigenvalues of the linearisation at X = 0 (formulation " + spec.formulation + ", k = " + spec.k + "), slowest decay first; click one to animate it."
    : shownModes.length + " of the " + data.modes.total + " eigenvalues (those of smallest |lambda|, in analyze's order and numbering; `cargo xtask analyze` lists all); click one to animate it.";
  const rows = document.getElementById("mode-rows");
  shownModes.forEach(function (m, index) {
    const tr = element("tr", undefined, "row");
    tr.dataset.index = String(index);
    tr.appendChild(element("td", String(m.number)));
    tr.appendChild(element("td", eigenvalueText(m)));
    tr.appendChild(element("td", isReal(m) ? "-" : number(Math.abs(m.im) / TAU, 4)));
    tr.appendChild(element("td", m.status === "damped" ? "" : m.status.toUpperCase(), m.status));
    tr.appendChild(element("td", m.label, "label"));
    tr.addEventListener("click", () => selectMode(index, true));
    rows.appendChild(tr);
  });

  function showParticipation() {
    const box = document.getElementById("participation");
    box.textContent = "";
    const title = document.getElementById("participation-title");
    if (state.mode < 0) { title.textContent = "(choose a mode)"; return; }
    const m = shownModes[state.mode];
    title.textContent = "of mode " + m.number + ", lambda = " + eigenvalueText(m);
    const group = function (heading, list) {
      if (!list.length) { return; }
      box.appendChild(element("div", heading, "hint"));
      for (const [name, share] of list) {
        const bar = element("div", undefined, "bar");
        const fill = element("span", undefined, "fill");
        fill.style.width = Math.max(1, Math.round(160 * share)) + "px";
        bar.appendChild(fill);
        bar.appendChild(element("span", name + " " + (100 * share).toFixed(1) + "%"));
        box.appendChild(bar);
      }
    };
    group("share of the mode's energy", m.participation);
    group("share of its elastic energy", m.elastic);
  }

  function selectMode(index, play) {
    state.mode = index;
    state.view = index >= 0 ? "mode" : "geometry";
    state.modePlaying = play;
    state.motionPlaying = false;
    for (const tr of rows.children) { tr.classList.toggle("selected", Number(tr.dataset.index) === index); }
    document.getElementById("mode-play").textContent = state.modePlaying ? "pause" : "play";
    document.getElementById("motion-play").textContent = "play";
    showParticipation();
    draw();
  }

  // The motion panel.
  const motion = data.motion;
  const timeInput = document.getElementById("time");
  if (motion) {
    document.getElementById("motion").hidden = false;
    const tEnd = motion.times[motion.times.length - 1];
    timeInput.max = String(tEnd);
    document.getElementById("motion-note").textContent = "(cargo xtask simulate: formulation " + motion.formulation +
      ", k = " + motion.k + ", engine " + motion.engine + ", from the paper's X(0); " + motion.times.length +
      " frames; the largest deflection, " + number(motion.largest_deflection, 3) + ", is drawn as the deflection scale times the vehicle's size)";
  }
  function setTime(t) {
    state.time = t;
    timeInput.value = String(t);
    document.getElementById("time-value").textContent = t.toFixed(2);
  }
  function showMotion(play) {
    state.view = "motion";
    state.mode = -1;
    state.modePlaying = false;
    state.motionPlaying = play;
    for (const tr of rows.children) { tr.classList.remove("selected"); }
    document.getElementById("motion-play").textContent = play ? "pause" : "play";
    showParticipation();
    draw();
    drawPlots();
  }

  function drawPlot(id, title, values) {
    const c = document.getElementById(id);
    const g = c.getContext("2d");
    const t = motion.curves.t;
    const left = 46, right = 10, top = 20, bottom = 24;
    const w = c.width - left - right, h = c.height - top - bottom;
    const positive = values.filter((v) => v > 0);
    if (!positive.length) { return; }
    const lo = Math.floor(Math.log10(Math.min(...positive)));
    const hi = Math.ceil(Math.log10(Math.max(...positive)));
    const span = Math.max(1, hi - lo);
    const tEnd = t[t.length - 1] || 1;
    const x = (s) => left + w * s / tEnd;
    const y = (v) => top + h * (1 - (Math.log10(Math.max(v, Math.pow(10, lo))) - lo) / span);
    g.fillStyle = "#fff";
    g.fillRect(0, 0, c.width, c.height);
    g.strokeStyle = "#ddd";
    g.fillStyle = "#555";
    g.font = "11px sans-serif";
    g.lineWidth = 1;
    const step = Math.ceil(span / 5);
    for (let d = lo; d <= hi; d += step) {
      g.beginPath(); g.moveTo(left, y(Math.pow(10, d))); g.lineTo(left + w, y(Math.pow(10, d))); g.stroke();
      g.textAlign = "right"; g.textBaseline = "middle";
      g.fillText("1e" + d, left - 4, y(Math.pow(10, d)));
    }
    g.textAlign = "center"; g.textBaseline = "top";
    for (let k = 0; k <= 4; k++) { g.fillText(number(tEnd * k / 4, 3), x(tEnd * k / 4), top + h + 4); }
    g.textAlign = "left"; g.textBaseline = "top"; g.fillStyle = "#222"; g.font = "12px sans-serif";
    g.fillText(title + " (log scale) against t [s]", left, 3);
    g.strokeStyle = "#1f4e9c"; g.lineWidth = 1.5;
    g.beginPath();
    values.forEach((v, i) => (i ? g.lineTo(x(t[i]), y(v)) : g.moveTo(x(t[i]), y(v))));
    g.stroke();
    g.strokeStyle = "#d62728"; g.lineWidth = 1;
    g.beginPath(); g.moveTo(x(state.time), top); g.lineTo(x(state.time), top + h); g.stroke();
  }
  function drawPlots() {
    if (!motion) { return; }
    drawPlot("plot-norm", "||X(t)||", motion.curves.norm);
    drawPlot("plot-lyapunov", "V(t)", motion.curves.lyapunov);
  }

  // Controls.
  document.getElementById("reset").addEventListener("click", function () {
    state.camera = Object.assign({}, DEFAULT_CAMERA);
    draw();
  });
  document.getElementById("geometry").addEventListener("click", () => selectMode(-1, false));
  document.getElementById("amplitude").addEventListener("input", function (e) {
    state.amplitude = Number(e.target.value);
    draw();
  });
  document.getElementById("mode-play").addEventListener("click", function () {
    if (state.mode < 0) { selectMode(0, true); return; }
    state.modePlaying = !state.modePlaying;
    document.getElementById("mode-play").textContent = state.modePlaying ? "pause" : "play";
  });
  document.getElementById("motion-show").addEventListener("click", () => showMotion(false));
  document.getElementById("motion-play").addEventListener("click", function () {
    if (state.view !== "motion") { showMotion(true); return; }
    if (!state.motionPlaying && state.time >= Number(timeInput.max)) { setTime(0); }
    state.motionPlaying = !state.motionPlaying;
    document.getElementById("motion-play").textContent = state.motionPlaying ? "pause" : "play";
  });
  timeInput.addEventListener("input", function () {
    setTime(Number(timeInput.value));
    if (state.view !== "motion") { showMotion(false); } else { draw(); drawPlots(); }
  });
  document.getElementById("speed").addEventListener("change", (e) => { state.speed = Number(e.target.value); });
  document.getElementById("exaggeration").addEventListener("input", function (e) {
    state.exaggeration = Number(e.target.value);
    draw();
  });

  // Drag to rotate, wheel to zoom, hover to name a part.
  let dragging = null;
  canvas.addEventListener("mousedown", (e) => { dragging = [e.clientX, e.clientY]; });
  window.addEventListener("mouseup", () => { dragging = null; });
  const tooltip = document.getElementById("tooltip");
  canvas.addEventListener("mousemove", function (e) {
    const box = canvas.getBoundingClientRect();
    if (dragging) {
      state.camera.azimuth -= 0.01 * (e.clientX - dragging[0]);
      state.camera.elevation = Math.max(-1.55, Math.min(1.55, state.camera.elevation + 0.01 * (e.clientY - dragging[1])));
      dragging = [e.clientX, e.clientY];
      tooltip.hidden = true;
      draw();
      return;
    }
    const part = partAt(e.clientX - box.left, e.clientY - box.top);
    tooltip.hidden = !part;
    if (part) {
      tooltip.textContent = part;
      tooltip.style.left = (e.clientX - box.left + 14) + "px";
      tooltip.style.top = (e.clientY - box.top + 10) + "px";
    }
  });
  canvas.addEventListener("mouseleave", () => { tooltip.hidden = true; });
  canvas.addEventListener("wheel", function (e) {
    e.preventDefault();
    state.camera.zoom = Math.max(0.1, Math.min(20, state.camera.zoom * Math.exp(-0.0015 * e.deltaY)));
    draw();
  }, { passive: false });

  function partAt(x, y) {
    for (let k = drawn.length - 1; k >= 0; k--) {
      const p = drawn[k];
      const hit = p.kind === "polygon" ? inside(p.points, x, y)
        : p.kind === "disc" ? Math.hypot(p.points[0][0] - x, p.points[0][1] - y) <= p.radius
          : p.kind === "ellipse" ? insideEllipse(p, x, y)
            : nearLine(p.points, x, y);
      if (hit) { return p.part; }
    }
    return null;
  }
  function inside(points, x, y) {
    let result = false;
    for (let i = 0, j = points.length - 1; i < points.length; j = i++) {
      const [xi, yi] = points[i], [xj, yj] = points[j];
      if ((yi > y) !== (yj > y) && x < (xj - xi) * (y - yi) / (yj - yi) + xi) { result = !result; }
    }
    return result;
  }
  function insideEllipse(p, x, y) {
    const dx = x - p.points[0][0], dy = y - p.points[0][1];
    const c = Math.cos(p.angle), s = Math.sin(p.angle);
    const a = (c * dx + s * dy) / p.radii[0], b = (-s * dx + c * dy) / p.radii[1];
    return a * a + b * b <= 1;
  }
  function nearLine(points, x, y) {
    for (let k = 1; k < points.length; k++) {
      const [ax, ay] = points[k - 1], [bx, by] = points[k];
      const dx = bx - ax, dy = by - ay;
      const t = Math.max(0, Math.min(1, ((x - ax) * dx + (y - ay) * dy) / (dx * dx + dy * dy || 1)));
      if (Math.hypot(ax + t * dx - x, ay + t * dy - y) < 4) { return true; }
    }
    return false;
  }

  // The animation: one cycle of a mode per two seconds; the motion at `speed` times real time.
  let last = null;
  function tick(now) {
    const dt = last === null ? 0 : Math.min(0.1, (now - last) / 1000);
    last = now;
    if (state.view === "mode" && state.modePlaying) {
      state.phase = (state.phase + dt / 2) % 1;
      draw();
    } else if (state.view === "motion" && state.motionPlaying) {
      const tEnd = Number(timeInput.max);
      setTime(Math.min(tEnd, state.time + dt * state.speed));
      if (state.time >= tEnd) {
        state.motionPlaying = false;
        document.getElementById("motion-play").textContent = "play";
      }
      draw();
      drawPlots();
    }
    requestAnimationFrame(tick);
  }

  // The status a headless browser reads: errors, what is shown, the camera that maps a body
  // point p to the page pixel (left + centre_x + scale p.right, top + centre_y - scale p.up), and
  // the beams the last frame drew (segment count; per beam its nodes in canvas pixels) and the
  // appendages from modal data (per appendage A and c in canvas pixels).
  function pageBox(e) {
    const box = e.getBoundingClientRect();
    return { left: box.left + window.scrollX, top: box.top + window.scrollY, width: e.width, height: e.height };
  }
  window.viewStatus = function () {
    const frame = cameraFrame();
    document.getElementById("status").textContent = JSON.stringify({
      ready: true,
      errors: window.viewErrors,
      view: state.view,
      mode: state.mode >= 0 ? shownModes[state.mode].number : null,
      phase: state.phase,
      time: state.time,
      draw_ms: drawMilliseconds,
      beam_segments: lastBeams.segments,
      beam_nodes: lastBeams.nodes,
      modal_points: lastModals,
      camera: { right: frame.right, up: frame.up, toward: frame.toward, scale: frame.scale, centre: frame.centre,
        azimuth: state.camera.azimuth, elevation: state.camera.elevation },
      canvas: pageBox(canvas),
      plots: motion ? [pageBox(document.getElementById("plot-norm")), pageBox(document.getElementById("plot-lyapunov"))] : [],
    });
  };

  // The fragment fixes what is shown, for links and for tests: `#mode=3&phase=0.25` (the mode
  // numbered 3 in analyze's list, still at phase 0.25), `#time=12.5` (the motion at t = 12.5,
  // still), `#amplitude=0.3`, `#exaggeration=0.3`.
  const fragment = new URLSearchParams(window.location.hash.replace(/^#/, ""));
  if (fragment.has("exaggeration")) {
    state.exaggeration = Number(fragment.get("exaggeration"));
    document.getElementById("exaggeration").value = String(state.exaggeration);
  }
  if (fragment.has("amplitude")) {
    state.amplitude = Number(fragment.get("amplitude"));
    document.getElementById("amplitude").value = String(state.amplitude);
  }
  if (fragment.has("mode")) {
    const index = shownModes.findIndex((m) => m.number === Number(fragment.get("mode")));
    if (index < 0) {
      window.viewErrors.push("fragment: mode " + fragment.get("mode") + " is not among the shown modes");
    }
    state.phase = fragment.has("phase") ? Number(fragment.get("phase")) : 0;
    selectMode(index, !fragment.has("phase"));
  } else if (fragment.has("time") && motion) {
    setTime(Number(fragment.get("time")));
    showMotion(false);
  } else {
    selectMode(-1, false);
  }
  // `#frames=20` draws the shown state 20 more times and reports the mean duration of a frame
  // (the smoothness check of large models).
  if (fragment.has("frames")) {
    const count = Math.max(1, Number(fragment.get("frames")));
    const started = performance.now();
    for (let k = 0; k < count; k++) { draw(); }
    drawMilliseconds = (performance.now() - started) / count;
  }
  drawPlots();
  window.viewStatus();
  requestAnimationFrame(tick);
})();
