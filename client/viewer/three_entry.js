// The parts of three.js the match viewer uses, bundled by esbuild into one classic script that
// defines the global THREE (a page opened from file:// cannot load ES modules from files).
export {
  AmbientLight,
  BufferAttribute,
  BufferGeometry,
  Color,
  DirectionalLight,
  DoubleSide,
  Mesh,
  MeshLambertMaterial,
  PerspectiveCamera,
  Scene,
  SRGBColorSpace,
  WebGLRenderer,
} from 'three';
