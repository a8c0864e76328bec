// The report page's own style and script. The page is one HTML file: the
// libraries (three.js, its OrbitControls, Chart.js) are pasted in as <script>
// blocks at generation time, the data as one JSON block (see page.h).
// Everything below is plain DOM + three.js scene set-up; the rendering itself
// is three.js (no WebGL calls here).
#include "report/page_template.h"

namespace texture::report {

const char* page_style() {
  return R"CSS(
body{font:14px/1.4 system-ui,sans-serif;margin:0;background:#f4f4f4;color:#222}
header{padding:8px 16px;background:#222;color:#eee}
header h1{font-size:18px;margin:0}
header .sub{color:#aaa;font-size:12px}
#errors{color:#b00;font-weight:bold}
main{padding:8px 16px}
.row{display:flex;gap:12px;flex-wrap:wrap;align-items:flex-start}
#viewer{width:640px;height:640px;background:#fff;border:1px solid #ccc;position:relative}
#atlas-pane{max-width:420px}
#atlas-pane img{width:400px;height:400px;image-rendering:pixelated;border:1px solid #ccc;background:#fff}
.controls label{margin-right:12px;white-space:nowrap}
.controls{margin:6px 0;max-width:640px}
#view-list button{margin:2px;padding:2px 6px}
#view-list button.sel{background:#246;color:#fff}
#view-detail figure{display:inline-block;margin:4px;text-align:center}
#view-detail img{width:192px;height:auto;border:1px solid #ccc;background:#fff}
#view-detail figcaption{font-size:12px;color:#555}
table.facts{border-collapse:collapse;margin:4px 0 12px 0;font-size:12px}
table.facts td{border:1px solid #ddd;padding:2px 6px;vertical-align:top;background:#fff}
table.facts td.k{font-weight:bold;white-space:nowrap}
table.facts td.cmd{font-family:monospace;word-break:break-all}
#sheet img{max-width:100%;margin:2px;border:1px solid #ccc}
#loss-box{width:640px;height:320px;background:#fff;border:1px solid #ccc}
body.solo header,body.solo main>*:not(#viewer-row),body.solo #atlas-pane,body.solo .controls{display:none}
body.solo main{padding:0}
body.solo #viewer{position:fixed;left:0;top:0;width:100vw;height:100vh;border:0}
)CSS";
}

const char* page_script() {
  return R"JS(
(function () {
  'use strict';
  var errors = [];
  function showErrors() {
    document.body.dataset.errors = String(errors.length);
    var el = document.getElementById('errors');
    if (el) el.textContent = errors.length ? 'page errors: ' + errors.join('; ') : '';
  }
  window.addEventListener('error', function (e) { errors.push(String(e.message || e)); showErrors(); });
  var D = JSON.parse(document.getElementById('report-data').textContent);

  // #view=AZ,POLAR,R (degrees, degrees, units: render/camera.h), &solo (the viewer alone,
  // filling the window), &lit, &unlit, &bg=RRGGBB.
  var hash = {};
  location.hash.replace(/^#/, '').split('&').forEach(function (kv) {
    if (!kv) return;
    var i = kv.indexOf('=');
    hash[i < 0 ? kv : kv.slice(0, i)] = i < 0 ? '' : decodeURIComponent(kv.slice(i + 1));
  });
  var solo = 'solo' in hash;
  if (solo) document.body.classList.add('solo');

  function el(tag, attrs, text) {
    var e = document.createElement(tag);
    for (var k in attrs || {}) e.setAttribute(k, attrs[k]);
    if (text !== undefined) e.textContent = text;
    return e;
  }
  function bytes(b64) {
    var s = atob(b64), out = new Uint8Array(s.length);
    for (var i = 0; i < s.length; ++i) out[i] = s.charCodeAt(i);
    return out.buffer;
  }

  // ---- header and facts -------------------------------------------------------------------
  document.getElementById('title').textContent = D.title || 'texture.cpp';
  document.getElementById('subtitle').textContent = D.subtitle || '';
  function valueText(v) {
    if (v === null || v === undefined) return '';
    if (typeof v === 'number') return String(Math.round(v * 1000) / 1000);
    if (typeof v === 'object') return JSON.stringify(v);
    return String(v);
  }
  // An object's keys, or [name, value] pairs in the order given (the run's facts).
  function factTable(obj) {
    var t = el('table', {class: 'facts'});
    var rows = Array.isArray(obj) ? obj : Object.keys(obj).map(function (k) { return [k, obj[k]]; });
    rows.forEach(function (kv) {
      var tr = el('tr'), k = kv[0], v = kv[1];
      tr.appendChild(el('td', {class: 'k'}, k));
      var td = el('td', k === 'command line' ? {class: 'cmd'} : {});
      if (v && typeof v === 'object' && !Array.isArray(v) && Object.keys(v).length) td.appendChild(factTable(v));
      else td.textContent = valueText(v);
      tr.appendChild(td);
      t.appendChild(tr);
    });
    return t;
  }
  var facts = document.getElementById('facts');
  if (D.highlights && Object.keys(D.highlights).length) {
    facts.appendChild(el('h3', {}, 'Run'));
    facts.appendChild(factTable(D.highlights));
  }
  Object.keys(D.files || {}).forEach(function (name) {
    var v = D.files[name];
    var det = el('details');
    det.appendChild(el('summary', {}, name));
    det.appendChild(typeof v === 'object' && v !== null ? factTable(v) : el('pre', {}, String(v)));
    facts.appendChild(det);
  });
  (D.notes || []).forEach(function (n) { facts.appendChild(el('p', {}, n)); });

  // ---- the viewer -------------------------------------------------------------------------
  var box = document.getElementById('viewer');
  var ready = {mesh: !D.mesh, texture: !D.texture};
  function markReady(what) {
    ready[what] = true;
    if (ready.mesh && ready.texture) {
      render();
      document.body.dataset.loadMs = String(Math.round(performance.now()));
      document.body.dataset.status = 'ready';
    }
  }
  // A mesh with no texture opens lit, in a clay colour: white and unlit on a white page it
  // would show nothing (issue 28). &unlit turns that off.
  var bare = !!D.mesh && !D.texture && !D.mesh.colors;
  var renderer, scene, camera, controls, mesh, wire, seams, markers, lit = 'lit' in hash || (bare && !('unlit' in hash));
  var unlitMat, litMat;
  function render() { if (renderer) renderer.render(scene, camera); }
  if (!D.mesh) {
    // A concept's page has no mesh to show: its training comes first.
    if (D.learn && !D.texture) document.getElementById('viewer-row').style.display = 'none';
    else box.appendChild(el('p', {}, 'No mesh in this report.'));
    if (!D.texture) markReady('mesh');  // nothing to wait for
  } else {
    renderer = new THREE.WebGLRenderer({antialias: !solo, preserveDrawingBuffer: true});
    renderer.setPixelRatio(solo ? 1 : (window.devicePixelRatio || 1));
    box.appendChild(renderer.domElement);
    scene = new THREE.Scene();
    scene.background = new THREE.Color('#' + (hash.bg || 'ffffff'));
    var cam = D.camera;
    camera = new THREE.PerspectiveCamera(cam.fov_deg, 1, 0.01, 100);
    var target = new THREE.Vector3(cam.look_at[0], cam.look_at[1], cam.look_at[2]);
    // render/camera.h: eye = r (sin p sin a, cos p, sin p cos a), up +Y, looking at look_at.
    function setView(a, p, r) {
      a *= Math.PI / 180; p *= Math.PI / 180;
      camera.position.set(r * Math.sin(p) * Math.sin(a), r * Math.cos(p), r * Math.sin(p) * Math.cos(a));
      camera.up.set(0, 1, 0);
      camera.lookAt(target);
      if (controls) { controls.target.copy(target); controls.update(); }
    }
    var start = (hash.view || '0,60,1.5').split(',').map(Number);
    if (start.length !== 3 || start.some(isNaN)) { errors.push('bad #view=' + hash.view); showErrors(); start = [0, 60, 1.5]; }
    setView(start[0], start[1], start[2]);
    controls = new THREE.OrbitControls(camera, renderer.domElement);
    controls.target.copy(target);
    controls.update();
    controls.addEventListener('change', render);
    function resize() {
      var w = box.clientWidth, h = box.clientHeight;
      renderer.setSize(w, h);
      camera.aspect = w / h;
      camera.updateProjectionMatrix();
      render();
    }
    window.addEventListener('resize', resize);

    var g = new THREE.BufferGeometry();
    g.setAttribute('position', new THREE.BufferAttribute(new Float32Array(bytes(D.mesh.positions)), 3));
    g.setAttribute('uv', new THREE.BufferAttribute(new Float32Array(bytes(D.mesh.uvs)), 2));
    g.setIndex(new THREE.BufferAttribute(new Uint32Array(bytes(D.mesh.indices)), 1));
    // Vertex colours (`--colors vertex`) multiply the white base colour.
    var vc = !!D.mesh.colors;
    if (vc) g.setAttribute('color', new THREE.BufferAttribute(new Float32Array(bytes(D.mesh.colors)), 3));
    g.computeVertexNormals();
    // Colour management off: r111 passes texels through (LinearEncoding in and out), so the
    // unlit view shows the atlas values as `texture render` samples them.
    var base = bare ? 0xb08d6a : 0xffffff;
    unlitMat = new THREE.MeshBasicMaterial({color: base, side: THREE.DoubleSide, vertexColors: vc ? (THREE.VertexColors || true) : false});
    litMat = new THREE.MeshStandardMaterial({color: base, side: THREE.DoubleSide, roughness: 0.8, metalness: 0, vertexColors: vc ? (THREE.VertexColors || true) : false});
    mesh = new THREE.Mesh(g, lit ? litMat : unlitMat);
    scene.add(mesh);
    scene.add(new THREE.AmbientLight(0xffffff, 0.45));
    var sun = new THREE.DirectionalLight(0xffffff, 0.75);
    sun.position.set(1, 2, 1);
    camera.add(sun);
    scene.add(camera);

    wire = new THREE.LineSegments(new THREE.WireframeGeometry(g), new THREE.LineBasicMaterial({color: 0x333333, transparent: true, opacity: 0.35}));
    wire.visible = false;
    scene.add(wire);
    if (D.mesh.seams) {
      var sg = new THREE.BufferGeometry();
      sg.setAttribute('position', g.getAttribute('position'));
      sg.setIndex(new THREE.BufferAttribute(new Uint32Array(bytes(D.mesh.seams)), 1));
      seams = new THREE.LineSegments(sg, new THREE.LineBasicMaterial({color: 0xff2020}));
      seams.visible = false;
      scene.add(seams);
    }

    // The camera path: one marker per painted view, a line to the target, clickable.
    markers = new THREE.Group();
    markers.visible = !solo;
    (D.views || []).forEach(function (v, i) {
      var a = v.azimuth * Math.PI / 180, p = v.polar * Math.PI / 180, r = v.radius;
      var pos = new THREE.Vector3(r * Math.sin(p) * Math.sin(a), r * Math.cos(p), r * Math.sin(p) * Math.cos(a));
      var dot = new THREE.Mesh(new THREE.SphereGeometry(0.03, 12, 8), new THREE.MeshBasicMaterial({color: !v.painted ? 0xaaaaaa : v.extra ? 0xff8000 : 0x2060ff}));
      dot.position.copy(pos);
      dot.userData.view = i;
      markers.add(dot);
      var lg = new THREE.BufferGeometry().setFromPoints([pos, target]);
      markers.add(new THREE.Line(lg, new THREE.LineBasicMaterial({color: 0x88aaff})));
    });
    scene.add(markers);
    var ray = new THREE.Raycaster(), down = null;
    renderer.domElement.addEventListener('pointerdown', function (e) { down = [e.clientX, e.clientY]; });
    renderer.domElement.addEventListener('pointerup', function (e) {
      if (!down || Math.abs(e.clientX - down[0]) + Math.abs(e.clientY - down[1]) > 4) return;
      var rect = renderer.domElement.getBoundingClientRect();
      ray.setFromCamera(new THREE.Vector2((e.clientX - rect.left) / rect.width * 2 - 1, -((e.clientY - rect.top) / rect.height) * 2 + 1), camera);
      var hit = ray.intersectObjects(markers.children.filter(function (o) { return o.userData.view !== undefined; }));
      if (hit.length) selectView(hit[0].object.userData.view);
    });

    if (D.texture) {
      new THREE.TextureLoader().load(D.texture, function (tex) {
        // OBJ convention (v up, row 0 of the PNG at v = 1): three's default flipY.
        tex.flipY = true;
        // Plain bilinear, as render/texture_sampling.h samples (no mipmaps in the compare view).
        tex.generateMipmaps = !solo;
        tex.minFilter = solo ? THREE.LinearFilter : THREE.LinearMipmapLinearFilter;
        tex.magFilter = THREE.LinearFilter;
        tex.wrapS = tex.wrapT = THREE.ClampToEdgeWrapping;
        unlitMat.map = tex; litMat.map = tex;
        unlitMat.needsUpdate = litMat.needsUpdate = true;
        markReady('texture');
      }, undefined, function () { errors.push('the texture did not decode'); showErrors(); });
    }
    resize();
    markReady('mesh');
    window.textureViewer = {setView: setView, render: render};
  }

  // ---- toggles ----------------------------------------------------------------------------
  function toggle(id, on, fn) {
    var c = document.getElementById(id);
    if (!c) return;
    c.checked = on;
    c.addEventListener('change', function () { fn(c.checked); render(); });
  }
  if (mesh) {
    toggle('t-lit', lit, function (on) { mesh.material = on ? litMat : unlitMat; });
    toggle('t-wire', false, function (on) { wire.visible = on; });
    toggle('t-seams', false, function (on) { if (seams) seams.visible = on; });
    toggle('t-cams', !solo, function (on) { markers.visible = on; });
  }
  if (D.texture) document.getElementById('atlas').src = D.texture;
  else document.getElementById('atlas-pane').style.display = 'none';

  // ---- views ------------------------------------------------------------------------------
  var list = document.getElementById('view-list'), detail = document.getElementById('view-detail');
  var names = [['render', 'render'], ['trimap', 'trimap overlay'], ['input', 'diffusion input'],
               ['output', 'diffusion output'], ['atlas', 'atlas after']];
  function selectView(i) { showView(i, true); }
  function showView(i, moveCamera) {
    var v = D.views[i];
    Array.prototype.forEach.call(list.children, function (b, j) { b.className = j === i ? 'sel' : ''; });
    detail.innerHTML = '';
    detail.appendChild(el('div', {}, 'view ' + v.index + ': azimuth ' + v.azimuth + ', polar ' + v.polar + ', radius ' + v.radius +
                                      (v.direction ? ' (' + v.direction + ')' : '') + (v.extra ? ', extra view (--views auto)' : '') + (v.seconds ? ', ' + valueText(v.seconds) + ' s' : '') +
                                      (v.painted ? '' : ' (not painted yet)')));
    names.forEach(function (n) {
      if (!v.images || !v.images[n[0]]) return;
      var f = el('figure');
      f.appendChild(el('img', {src: v.images[n[0]], alt: n[1]}));
      f.appendChild(el('figcaption', {}, n[1]));
      detail.appendChild(f);
    });
    if (moveCamera && window.textureViewer && !solo) window.textureViewer.setView(v.azimuth, v.polar, v.radius);
  }
  (D.views || []).forEach(function (v, i) {
    var b = el('button', v.extra ? {title: 'extra view (--views auto)'} : {}, String(v.index) + (v.extra ? '+' : '') + (v.direction ? ' ' + v.direction : ''));
    b.addEventListener('click', function () { selectView(i); });
    list.appendChild(b);
  });
  if (!(D.views || []).length) document.getElementById('views').style.display = 'none';
  else if (!solo) showView(Math.max(0, D.views.filter(function (v) { return v.painted; }).length - 1), false);

  // ---- learn: contact sheet and loss curve (Chart.js) -------------------------------------
  var learn = document.getElementById('learn');
  if (D.learn) {
    var sheet = document.getElementById('sheet');
    (D.learn.images || []).forEach(function (src) { sheet.appendChild(el('img', {src: src})); });
    if ((D.learn.photos || []).length) {
      // `learn --images`: the photos in the sheet's order.
      var ol = el('ol', {id: 'photo-list'});
      D.learn.photos.forEach(function (p) {
        ol.appendChild(el('li', {title: p.path || ''}, (p.file || p.path) + ' (' + p.width + 'x' + p.height +
                                                       (p.mask ? ', mask: ' + p.mask : '') +
                                                       (p.direction ? ', ' + p.direction : '') + ')'));
      });
      sheet.appendChild(ol);
    }
    var L = D.learn.losses;
    if (L && L.step && L.step.length && window.Chart) {
      new Chart(document.getElementById('loss'), {
        type: 'line',
        data: {datasets: [{label: 'loss', data: L.step.map(function (s, i) { return {x: s, y: L.loss[i]}; }),
                           borderColor: '#2060ff', pointRadius: 0, borderWidth: 1}]},
        options: {animation: false, responsive: true, maintainAspectRatio: false, parsing: false,
                  scales: {x: {type: 'linear', title: {display: true, text: 'step'}},
                           y: {title: {display: true, text: 'epsilon MSE'}}}}
      });
    } else {
      document.getElementById('loss-box').textContent = 'No losses recorded.';
    }
  } else {
    learn.style.display = 'none';
  }
  showErrors();
})();
)JS";
}

const char* page_body() {
  return R"HTML(
<header><h1 id="title"></h1><div class="sub" id="subtitle"></div><div id="errors"></div></header>
<main>
<div class="row" id="viewer-row">
  <div><div id="viewer"></div>
    <div class="controls">
      <label><input type="checkbox" id="t-lit"> lit</label>
      <label><input type="checkbox" id="t-wire"> wireframe</label>
      <label><input type="checkbox" id="t-seams"> UV seams</label>
      <label><input type="checkbox" id="t-cams"> cameras</label>
      <span class="sub">drag: orbit, wheel: zoom, right drag: pan; click a camera to see its view</span>
    </div>
  </div>
  <div id="atlas-pane"><div>atlas</div><img id="atlas" alt="texture atlas"></div>
</div>
<section id="views"><h2>Views</h2><div id="view-list"></div><div id="view-detail"></div></section>
<section id="learn"><h2>Training</h2><div id="sheet"></div><div id="loss-box"><canvas id="loss"></canvas></div></section>
<section><h2>Facts</h2><div id="facts"></div></section>
</main>
)HTML";
}

}  // namespace texture::report
