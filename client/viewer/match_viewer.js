// The match viewer: one panel per animation (the query, then its matches best first), each a
// three.js mesh coloured by spatio-temporal segment. One timeline runs over the query's frames;
// every match shows the frame its alignment pairs with the current query frame.
//
// Input: window.GALLOP_MATCHES from matches.js (written by the gallop binary, see docs/formats.md
// "Match viewer"). Sets document.body.dataset.ready = "true" once every panel has drawn.
(function () {
  'use strict';

  const data = window.GALLOP_MATCHES;
  const FRAMES_PER_SECOND = 24;
  const BACKGROUND = 0x30343a;

  function decodeBase64(text) {
    const binary = atob(text);
    const bytes = new Uint8Array(binary.length);
    for (let i = 0; i < binary.length; ++i) bytes[i] = binary.charCodeAt(i);
    return bytes.buffer;
  }

  // sRGB byte -> linear float, so that the colours on screen are the ones of the PLY export.
  const SRGB_TO_LINEAR = new Float32Array(256);
  for (let i = 0; i < 256; ++i) {
    const c = i / 255;
    SRGB_TO_LINEAR[i] = c <= 0.04045 ? c / 12.92 : Math.pow((c + 0.055) / 1.055, 2.4);
  }

  // Index of the value in the ascending array `sorted` nearest to `x` (the lower on ties).
  function nearestIndex(sorted, x) {
    let lo = 0;
    let hi = sorted.length - 1;
    while (lo < hi) {
      const mid = (lo + hi) >> 1;
      if (sorted[mid] < x) lo = mid + 1;
      else hi = mid;
    }
    if (lo > 0 && x - sorted[lo - 1] <= sorted[lo] - x) return lo - 1;
    return lo;
  }

  // The frame of a match that its alignment pairs with query frame q. `blocks` are the matched
  // ranges ({query: {first, last}, match: {first, last}}), ascending. Inside a block the frames
  // are spread evenly; between two blocks they are interpolated; outside all of them the nearest
  // end holds. state: "matched", "between" or "outside".
  function mapFrame(q, blocks) {
    if (blocks.length === 0) return { frame: null, state: 'outside' };
    const lerp = (q0, q1, m0, m1) =>
      q1 === q0 ? m0 : Math.round(m0 + ((q - q0) * (m1 - m0)) / (q1 - q0));
    for (let i = 0; i < blocks.length; ++i) {
      const b = blocks[i];
      if (q < b.query.first) {
        if (i === 0) return { frame: b.match.first, state: 'outside' };
        const p = blocks[i - 1];
        return {
          frame: lerp(p.query.last, b.query.first, p.match.last, b.match.first),
          state: 'between',
        };
      }
      if (q <= b.query.last) {
        return {
          frame: lerp(b.query.first, b.query.last, b.match.first, b.match.last),
          state: 'matched',
        };
      }
    }
    return { frame: blocks[blocks.length - 1].match.last, state: 'outside' };
  }

  function rangeText(r) {
    return r.first === r.last ? String(r.first) : r.first + '\u2013' + r.last;
  }

  function formatNumber(x, digits) {
    return x === null || x === undefined ? '\u2013' : Number(x).toPrecision(digits);
  }

  // Shared view: rotation (radians), changed by dragging any panel, and the up axis ("y", the
  // OBJ convention, or "z"), chosen in the header or by the page address's #up=z.
  const view = { yaw: 0.5, pitch: 0.25, up: location.hash === '#up=z' ? 'z' : 'y' };

  // The file name of a path, for headings (the whole path is the tooltip).
  function baseName(path) {
    return path.split(/[\\/]/).pop();
  }

  class Panel {
    constructor(animation, heading, statsLines, cssClass) {
      this.animation = animation;
      this.element = document.createElement('section');
      this.element.className = 'panel ' + cssClass;
      const h2 = document.createElement('h2');
      h2.textContent = heading + baseName(animation.name);
      h2.title = animation.name;
      this.element.appendChild(h2);
      this.canvas = document.createElement('canvas');
      this.element.appendChild(this.canvas);
      for (const line of statsLines) {
        const p = document.createElement('p');
        p.className = 'stats';
        p.textContent = line;
        this.element.appendChild(p);
      }
      this.frameLine = document.createElement('p');
      this.frameLine.className = 'frame';
      this.element.appendChild(this.frameLine);
      document.getElementById('panels').appendChild(this.element);
      this.shownFrame = -1;
      this.shownKeyFrame = -1;
      this.setUpScene();
    }

    setUpScene() {
      const a = this.animation;
      this.positions = new Float32Array(decodeBase64(a.positions));
      this.triangles = new Uint32Array(decodeBase64(a.triangle_indices));
      this.colors = a.key_frames.map((k) => new Uint8Array(decodeBase64(k.colors)));
      this.renderer = new THREE.WebGLRenderer({
        canvas: this.canvas,
        antialias: true,
        // Keeps the picture after drawing, so it can be saved (and read back by tests).
        preserveDrawingBuffer: true,
      });
      this.renderer.setPixelRatio(window.devicePixelRatio || 1);
      this.renderer.setClearColor(BACKGROUND);
      this.scene = new THREE.Scene();
      this.scene.add(new THREE.AmbientLight(0xffffff, 1.2));
      const sun = new THREE.DirectionalLight(0xffffff, 2.0);
      sun.position.set(1, 2, 3);
      this.scene.add(sun);
      const corners = this.triangles.length;
      this.geometry = new THREE.BufferGeometry();
      this.geometry.setAttribute('position', new THREE.BufferAttribute(new Float32Array(corners * 3), 3));
      this.geometry.setAttribute('color', new THREE.BufferAttribute(new Float32Array(corners * 3), 3));
      const material = new THREE.MeshLambertMaterial({ vertexColors: true, side: THREE.DoubleSide });
      this.mesh = new THREE.Mesh(this.geometry, material);
      this.scene.add(this.mesh);
      this.fitCamera();
    }

    // The camera follows each shipped frame's bounding-box centre (an animal that walks away
    // stays in view) at the distance that holds the largest of those boxes.
    fitCamera() {
      const p = this.positions;
      const floatsPerFrame = this.animation.vertices * 3;
      this.centers = [];
      let radius = 1e-6;
      for (let base = 0; base < p.length; base += floatsPerFrame) {
        const lo = [Infinity, Infinity, Infinity];
        const hi = [-Infinity, -Infinity, -Infinity];
        for (let i = base; i < base + floatsPerFrame; i += 3) {
          for (let k = 0; k < 3; ++k) {
            lo[k] = Math.min(lo[k], p[i + k]);
            hi[k] = Math.max(hi[k], p[i + k]);
          }
        }
        this.centers.push(lo.map((l, k) => (l + hi[k]) / 2));
        radius = Math.max(radius, Math.hypot(hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]) / 2);
      }
      this.camera = new THREE.PerspectiveCamera(35, 1, radius / 100, radius * 100);
      this.distance = radius / Math.sin((35 / 2) * (Math.PI / 180)) * 1.05;
    }

    // Shows animation frame `frame` (the nearest shipped one), coloured by its key frame.
    setFrame(frame) {
      const a = this.animation;
      const slot = nearestIndex(a.shown_frames, frame);
      if (slot !== this.shownFrame) {
        this.shownFrame = slot;
        const base = slot * a.vertices * 3;
        const out = this.geometry.attributes.position.array;
        for (let c = 0; c < this.triangles.length; ++c) {
          const v = base + this.triangles[c] * 3;
          out[c * 3] = this.positions[v];
          out[c * 3 + 1] = this.positions[v + 1];
          out[c * 3 + 2] = this.positions[v + 2];
        }
        this.geometry.attributes.position.needsUpdate = true;
        this.geometry.computeVertexNormals();
      }
      const shown = a.shown_frames[slot];
      const k = a.key_frames.findIndex((kf) => kf.first <= shown && shown <= kf.last);
      if (k !== this.shownKeyFrame) {
        this.shownKeyFrame = k;
        const out = this.geometry.attributes.color.array;
        for (let t = 0; t < a.triangles; ++t) {
          for (let ch = 0; ch < 3; ++ch) {
            const value = k >= 0 ? SRGB_TO_LINEAR[this.colors[k][t * 3 + ch]] : 0.5;
            out[t * 9 + ch] = value;
            out[t * 9 + 3 + ch] = value;
            out[t * 9 + 6 + ch] = value;
          }
        }
        this.geometry.attributes.color.needsUpdate = true;
      }
      return shown;
    }

    draw() {
      const width = this.canvas.clientWidth;
      const height = this.canvas.clientHeight;
      if (this.canvas.width !== Math.floor(width * this.renderer.getPixelRatio())) {
        this.renderer.setSize(width, height, false);
        this.camera.aspect = width / Math.max(1, height);
        this.camera.updateProjectionMatrix();
      }
      const [cx, cy, cz] = this.centers[Math.max(0, this.shownFrame)];
      const d = this.distance;
      const across = d * Math.cos(view.pitch) * Math.sin(view.yaw);
      const toward = d * Math.cos(view.pitch) * Math.cos(view.yaw);
      const rise = d * Math.sin(view.pitch);
      if (view.up === 'z') {
        this.camera.up.set(0, 0, 1);
        this.camera.position.set(cx + across, cy - toward, cz + rise);
      } else {
        this.camera.up.set(0, 1, 0);
        this.camera.position.set(cx + across, cy + rise, cz + toward);
      }
      this.camera.lookAt(cx, cy, cz);
      this.renderer.render(this.scene, this.camera);
    }
  }

  function showError(message) {
    const div = document.createElement('div');
    div.className = 'error';
    div.textContent = message;
    document.getElementById('panels').appendChild(div);
  }

  function main() {
    if (!data) {
      showError('matches.js is missing or did not load.');
      return;
    }
    document.getElementById('title').textContent = data.title;
    document.title = data.title;
    const queryFrames = data.query.shown_frames;
    const first = queryFrames[0];
    const last = queryFrames[queryFrames.length - 1];

    const query = new Panel(data.query, 'Query: ',
      [data.query.frames + ' frames, ' + data.query.triangles + ' triangles'], 'query');
    const matches = data.matches.map((m) => {
      const measure = m.distance !== null && m.distance !== undefined
        ? ' \u00b7 distance ' + formatNumber(m.distance, 4)
        : ' \u00b7 score ' + formatNumber(m.score, 3) + ' \u00b7 rho ' + formatNumber(m.rho, 3);
      const stats = ['rank ' + m.rank + measure +
        (m.e_value !== null && m.e_value !== undefined ? ' \u00b7 E-value ' + formatNumber(m.e_value, 2) : '')];
      stats.push(m.matched_frames.length === 0 ? 'no frames matched'
        : 'matched: ' + m.matched_frames
          .map((b) => 'query ' + rangeText(b.query) + ' \u2194 ' + rangeText(b.match)).join(', '));
      const panel = new Panel(m.animation, '#' + m.rank + ' ', stats, 'match');
      panel.blocks = m.matched_frames;
      return panel;
    });

    const timeline = document.getElementById('timeline');
    const label = document.getElementById('frame-label');
    const playButton = document.getElementById('play');
    timeline.min = first;
    timeline.max = last;
    let current = first;
    let playing = last > first;
    playButton.textContent = playing ? 'Pause' : 'Play';

    function show(q) {
      current = q;
      timeline.value = q;
      label.textContent = 'query frame ' + q + ' (' + first + '\u2013' + last + ')';
      query.setFrame(q);
      query.frameLine.textContent = 'frame ' + q;
      query.draw();
      for (const panel of matches) {
        const mapped = mapFrame(q, panel.blocks);
        const frame = mapped.frame === null ? panel.animation.shown_frames[0] : mapped.frame;
        const shown = panel.setFrame(frame);
        panel.frameLine.textContent = 'frame ' + shown +
          (mapped.state === 'matched' ? ' (matched)' : mapped.state === 'between' ? ' (between matched ranges)' : ' (outside the match)');
        panel.frameLine.className = 'frame ' + mapped.state;
        panel.draw();
      }
    }

    timeline.addEventListener('input', () => {
      playing = false;
      playButton.textContent = 'Play';
      show(Number(timeline.value));
    });
    playButton.addEventListener('click', () => {
      playing = !playing;
      playButton.textContent = playing ? 'Pause' : 'Play';
    });

    let dragging = null;
    window.addEventListener('pointerdown', (e) => {
      if (e.target.tagName === 'CANVAS') dragging = { x: e.clientX, y: e.clientY };
    });
    window.addEventListener('pointerup', () => { dragging = null; });
    window.addEventListener('pointermove', (e) => {
      if (!dragging) return;
      view.yaw -= (e.clientX - dragging.x) * 0.01;
      view.pitch = Math.max(-1.5, Math.min(1.5, view.pitch + (e.clientY - dragging.y) * 0.01));
      dragging = { x: e.clientX, y: e.clientY };
      show(current);
    });
    window.addEventListener('resize', () => show(current));
    const upChoice = document.getElementById('up');
    upChoice.value = view.up;
    upChoice.addEventListener('change', () => {
      view.up = upChoice.value;
      show(current);
    });

    show(first);
    document.body.dataset.ready = 'true';

    let lastStep = performance.now();
    function tick(now) {
      if (playing && now - lastStep >= 1000 / FRAMES_PER_SECOND) {
        lastStep = now;
        show(current >= last ? first : current + 1);
      }
      requestAnimationFrame(tick);
    }
    requestAnimationFrame(tick);
  }

  main();
})();
