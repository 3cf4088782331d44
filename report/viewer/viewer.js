// The report page's 3D viewer: shows one clump at a time from the glTF (.glb) files written by
// `pebbledem process` or `pebbledem export`, placed inline in the page as base64 in
// <script type="application/json" id="viewer-meshes"> ({"id": "base64 of the .glb", ...}).
// Drag to turn, scroll to zoom, right-drag to pan. The viewer's element records its state for
// the browser test: data-state "loading", "ready" or "error", data-clump, data-triangles.
import * as THREE from 'three';
import { GLTFLoader } from 'three/examples/jsm/loaders/GLTFLoader.js';
import { OrbitControls } from 'three/examples/jsm/controls/OrbitControls.js';

function decodeBase64(text) {
  const binary = atob(text);
  const bytes = new Uint8Array(binary.length);
  for (let i = 0; i < binary.length; ++i) bytes[i] = binary.charCodeAt(i);
  return bytes.buffer;
}

function fail(root, info, message) {
  root.dataset.state = 'error';
  info.textContent = message;
  console.error('pebbledem viewer: ' + message);
}

function start() {
  const root = document.getElementById('viewer');
  if (!root) return;
  const info = root.querySelector('.viewer-info');
  const select = root.querySelector('select');
  const canvas = root.querySelector('canvas');
  const meshes = JSON.parse(document.getElementById('viewer-meshes').textContent);
  const ids = Object.keys(meshes);
  if (ids.length === 0) {
    fail(root, info, 'no meshes in the page');
    return;
  }

  let renderer;
  try {
    renderer = new THREE.WebGLRenderer({ canvas, antialias: true, preserveDrawingBuffer: true });
  } catch (e) {
    fail(root, info, 'WebGL is not available in this browser (' + e.message + ')');
    return;
  }
  renderer.setPixelRatio(window.devicePixelRatio || 1);
  const scene = new THREE.Scene();
  scene.background = new THREE.Color(0xf4f4f4);
  scene.add(new THREE.HemisphereLight(0xffffff, 0x606060, 1.6));
  const sun = new THREE.DirectionalLight(0xffffff, 2.0);
  sun.position.set(1, 2, 3);
  scene.add(sun);
  const camera = new THREE.PerspectiveCamera(35, 1, 1e-4, 10);
  camera.up.set(0, 0, 1); // the clump's Z (its shortest principal axis) up
  const controls = new OrbitControls(camera, canvas);
  const render = () => renderer.render(scene, camera);
  controls.addEventListener('change', render);

  const resize = () => {
    const width = canvas.clientWidth || 640;
    const height = canvas.clientHeight || 420;
    renderer.setSize(width, height, false);
    camera.aspect = width / height;
    camera.updateProjectionMatrix();
    render();
  };
  window.addEventListener('resize', resize);

  const material = new THREE.MeshStandardMaterial({
    color: 0xa3876a,
    roughness: 0.85,
    side: THREE.DoubleSide,
  });
  const loader = new GLTFLoader();
  let shown = null;

  const show = (id) => {
    root.dataset.state = 'loading';
    try {
      parse(id);
    } catch (error) {
      // GLTFLoader throws, rather than calls back, for data that is not glTF at all.
      fail(root, info, id + ': the glTF file does not load (' + error.message + ')');
    }
  };
  const parse = (id) => {
    loader.parse(
      decodeBase64(meshes[id]),
      '',
      (gltf) => {
        if (shown) scene.remove(shown);
        shown = gltf.scene;
        let triangles = 0;
        shown.traverse((node) => {
          if (!node.isMesh) return;
          if (!node.geometry.attributes.normal) node.geometry.computeVertexNormals();
          node.material = material;
          const index = node.geometry.index;
          triangles += (index ? index.count : node.geometry.attributes.position.count) / 3;
        });
        scene.add(shown);
        const box = new THREE.Box3().setFromObject(shown);
        const size = box.getSize(new THREE.Vector3());
        const centre = box.getCenter(new THREE.Vector3());
        const radius = 0.5 * size.length();
        controls.target.copy(centre);
        camera.position.copy(centre).add(new THREE.Vector3(1.6, -2.2, 1.2).multiplyScalar(radius));
        camera.near = radius / 100;
        camera.far = radius * 100;
        controls.update();
        resize();
        const mm = (v) => (1000 * v).toFixed(1);
        info.textContent = id + ': ' + triangles + ' triangles, ' + mm(size.x) + ' x ' +
          mm(size.y) + ' x ' + mm(size.z) + ' mm (its principal frame)';
        root.dataset.clump = id;
        root.dataset.triangles = String(triangles);
        root.dataset.readyMs = String(Math.round(performance.now()));
        root.dataset.state = 'ready';
      },
      (error) => fail(root, info, id + ': the glTF file does not load (' + error.message + ')'),
    );
  };

  for (const id of ids) {
    const option = document.createElement('option');
    option.value = id;
    option.textContent = id;
    select.appendChild(option);
  }
  select.addEventListener('change', () => show(select.value));
  show(ids[0]);
}

// After the page has loaded: the figures and tables show at once, the viewer a moment later.
if (document.readyState === 'complete') start();
else window.addEventListener('load', () => requestAnimationFrame(start));
