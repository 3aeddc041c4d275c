/* luz demo gallery: interactive surface viewers (written by `luz demo`, see viewer.rs).
 *
 * Every <div class="luz-viewers" data-mesh="NAME"> on the page becomes one WebGL viewer per
 * normal variant of the surface NAME, whose data a classic script (viewer/NAME.viewer.js) has
 * put into window.LUZ_VIEWER_DATA[NAME]: base64 of one little-endian buffer holding f32
 * positions, i16 (normalised) normals per variant and u16/u32 triangle indices, at the byte
 * offsets its fields give. Positions and indices are shared by the variants. The cameras of
 * one surface's viewers are linked: turning, zooming or panning one moves them all.
 *
 * After the first frames each viewer reads its pixels back (gl.readPixels right after
 * rendering) and counts as blank when (almost) every pixel is the background; the page then
 * sets data-webgl-viewers (viewers made) and data-webgl-blank (blank or failed) on <body> for
 * scripts/check-demo-page, and data-webgl-ms, the milliseconds from the start of the page's
 * navigation until every viewer had drawn its first frame. The page opened as index.html#viewers-only shows the viewers alone.
 * Needs the vendored three.js (window.THREE) loaded before it.
 */
(function () {
  'use strict';
  var BACKGROUND = [0xf4, 0xf4, 0xf4];

  function decodeBase64(text) {
    var bin = atob(text);
    var bytes = new Uint8Array(bin.length);
    for (var i = 0; i < bin.length; i++) bytes[i] = bin.charCodeAt(i);
    return bytes.buffer;
  }

  /* The shared geometry data of one surface: positions, indices, one normal array per variant. */
  function unpack(data) {
    var buf = decodeBase64(data.data);
    if (buf.byteLength !== data.bytes) {
      throw new Error('viewer data ' + data.name + ': ' + buf.byteLength + ' bytes, expected ' + data.bytes);
    }
    var positions = new Float32Array(buf, data.positions, 3 * data.vertices);
    var IndexArray = data.index_type === 'u16' ? Uint16Array : Uint32Array;
    var indices = new IndexArray(buf, data.indices, 3 * data.triangles);
    var normals = data.variants.map(function (v) {
      return new Int16Array(buf, v.normals, 3 * data.vertices);
    });
    return { positions: positions, indices: indices, normals: normals };
  }

  /* One viewer: a canvas in `box` showing the shared geometry with the normals of `variant`. */
  function makeViewer(box, data, arrays, k, size) {
    var variant = data.variants[k];
    var cell = document.createElement('div');
    cell.className = 'luz-viewer';
    var label = document.createElement('div');
    label.className = 'luz-viewer-label';
    label.textContent = variant.label + (variant.error ? ' — ' + variant.error : '');
    cell.appendChild(label);
    box.appendChild(cell);

    var renderer = new THREE.WebGLRenderer({ antialias: true });
    renderer.setPixelRatio(1);
    renderer.setSize(size, size);
    renderer.outputColorSpace = THREE.SRGBColorSpace;
    renderer.setClearColor(new THREE.Color('rgb(' + BACKGROUND.join(',') + ')'), 1);
    cell.insertBefore(renderer.domElement, label);

    var geometry = new THREE.BufferGeometry();
    geometry.setAttribute('position', new THREE.BufferAttribute(arrays.positions, 3));
    geometry.setAttribute('normal', new THREE.BufferAttribute(arrays.normals[k], 3, true));
    geometry.setIndex(new THREE.BufferAttribute(arrays.indices, 1));
    geometry.computeBoundingSphere();
    var material = new THREE.MeshStandardMaterial({ color: 0xd9cdb8, roughness: 0.3, metalness: 0.0 });
    var scene = new THREE.Scene();
    scene.add(new THREE.Mesh(geometry, material));
    scene.add(new THREE.HemisphereLight(0xffffff, 0x404040, 0.35));

    var sphere = geometry.boundingSphere;
    var camera = new THREE.PerspectiveCamera(data.view.fov_deg, 1, sphere.radius / 100, sphere.radius * 100);
    var forward = new THREE.Vector3().fromArray(data.view.forward).normalize();
    var distance = 1.08 * sphere.radius / Math.sin((data.view.fov_deg * Math.PI) / 360);
    camera.up.fromArray(data.view.up);
    camera.position.copy(sphere.center).addScaledVector(forward, -distance);
    camera.lookAt(sphere.center);
    // Headlight: a directional light fixed to the camera, from the still renders' light direction.
    var light = new THREE.DirectionalLight(0xffffff, 2.6);
    light.position.fromArray(data.view.light);
    light.target.position.set(0, 0, 0);
    camera.add(light);
    camera.add(light.target);
    scene.add(camera);

    var controls = new THREE.OrbitControls(camera, renderer.domElement);
    controls.target.copy(sphere.center);
    controls.enableDamping = false;
    controls.update();
    return { renderer: renderer, scene: scene, camera: camera, controls: controls };
  }

  /* Whether the last frame of `v` shows anything but background (read right after rendering). */
  function isBlank(v) {
    var gl = v.renderer.getContext();
    var w = gl.drawingBufferWidth, h = gl.drawingBufferHeight;
    var px = new Uint8Array(4 * w * h);
    gl.readPixels(0, 0, w, h, gl.RGBA, gl.UNSIGNED_BYTE, px);
    var object = 0, levels = {};
    for (var i = 0; i < px.length; i += 4) {
      var d = Math.abs(px[i] - BACKGROUND[0]) + Math.abs(px[i + 1] - BACKGROUND[1]) + Math.abs(px[i + 2] - BACKGROUND[2]);
      if (d > 12) {
        object++;
        levels[px[i] >> 3] = true;
      }
    }
    // Some of the frame is the object, and it is shaded (several grey levels), not flat.
    return object < 0.02 * w * h || Object.keys(levels).length < 4;
  }

  function start() {
    // '#viewers-only' shows the viewers alone, without captions (for screenshots: headless Chromium does not
    // capture a page scrolled to an anchor).
    if (location.hash === '#viewers-only') document.body.classList.add('viewers-only');
    var boxes = document.querySelectorAll('.luz-viewers');
    var made = 0, blank = 0;
    var all = window.LUZ_VIEWER_DATA || {};
    Array.prototype.forEach.call(boxes, function (box) {
      var name = box.getAttribute('data-mesh');
      var data = all[name];
      var expected = Number(box.getAttribute('data-variants')) || 0;
      if (!data) {
        console.error('viewer data for ' + name + ' did not load');
        blank += expected;
        return;
      }
      var viewers = [];
      try {
        var arrays = unpack(data);
        var size = Number(box.getAttribute('data-size')) || 360;
        for (var k = 0; k < data.variants.length; k++) viewers.push(makeViewer(box, data, arrays, k, size));
      } catch (e) {
        console.error('viewer ' + name + ': ' + e.message);
        var note = document.createElement('p');
        note.className = 'fail';
        note.textContent = 'The viewer could not start (' + e.message + '); the still renders above show the same normals.';
        box.appendChild(note);
        blank += Math.max(expected - viewers.length, 0);
      }
      made += viewers.length;
      // Reachable from the browser's console (and from tests) as LUZ_VIEWERS[name].
      (window.LUZ_VIEWERS = window.LUZ_VIEWERS || {})[name] = viewers;
      var syncing = false;
      function renderAll() {
        viewers.forEach(function (v) { v.renderer.render(v.scene, v.camera); });
      }
      viewers.forEach(function (v) {
        v.controls.addEventListener('change', function () {
          if (syncing) return;
          syncing = true;
          viewers.forEach(function (o) {
            if (o === v) return;
            o.camera.position.copy(v.camera.position);
            o.camera.quaternion.copy(v.camera.quaternion);
            o.camera.up.copy(v.camera.up);
            o.controls.target.copy(v.controls.target);
            o.controls.update();
          });
          syncing = false;
          renderAll();
        });
      });
      renderAll();
      viewers.forEach(function (v) {
        if (isBlank(v)) {
          blank++;
          console.error('viewer ' + name + ' (' + data.variants[viewers.indexOf(v)].label + ') rendered a blank frame');
        }
      });
    });
    document.body.setAttribute('data-webgl-viewers', String(made));
    document.body.setAttribute('data-webgl-ms', String(Math.round(performance.now())));
    document.body.setAttribute('data-webgl-blank', String(blank));
  }

  if (document.readyState === 'loading') document.addEventListener('DOMContentLoaded', start);
  else start();
})();
