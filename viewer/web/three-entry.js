// The parts of three.js the view uses; build-three.sh bundles them into three.bundle.js.
export {
  AmbientLight, BoxGeometry, BufferAttribute, BufferGeometry, CanvasTexture, Color,
  CylinderGeometry, DirectionalLight, GridHelper, Group, Line, LineBasicMaterial, LineLoop,
  Mesh, MeshBasicMaterial, MeshLambertMaterial, PerspectiveCamera, Quaternion, RingGeometry,
  Scene, SphereGeometry, Sprite, SpriteMaterial, TorusGeometry, Vector3, WebGLRenderer,
} from 'three';
