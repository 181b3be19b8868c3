// "Enter VR" on a headset browser: the scene drawn in the headset (the workstation turned to
// WebXR's y-up space), and each tracked hand's 25 WebXR joints streamed to the server, which
// retargets them onto the model through its input guard (docs/inputs.md, docs/viewer.md).
import * as THREE from 'three';
import type { Workshop } from './workshop';

/** WebXR's joint order (the XRHand's iteration order). */
const JOINTS = [
  'wrist',
  'thumb-metacarpal', 'thumb-phalanx-proximal', 'thumb-phalanx-distal', 'thumb-tip',
  'index-finger-metacarpal', 'index-finger-phalanx-proximal', 'index-finger-phalanx-intermediate', 'index-finger-phalanx-distal', 'index-finger-tip',
  'middle-finger-metacarpal', 'middle-finger-phalanx-proximal', 'middle-finger-phalanx-intermediate', 'middle-finger-phalanx-distal', 'middle-finger-tip',
  'ring-finger-metacarpal', 'ring-finger-phalanx-proximal', 'ring-finger-phalanx-intermediate', 'ring-finger-phalanx-distal', 'ring-finger-tip',
  'pinky-finger-metacarpal', 'pinky-finger-phalanx-proximal', 'pinky-finger-phalanx-intermediate', 'pinky-finger-phalanx-distal', 'pinky-finger-tip',
] as const;

/* Minimal typings of the WebXR hand API (not in TypeScript's DOM library). */
interface XRJointPoseLike { transform: { position: DOMPointReadOnly; orientation: DOMPointReadOnly } }
interface XRHandLike { get(name: string): unknown }
interface XRInputSourceLike { hand?: XRHandLike; handedness: string }
interface XRFrameLike { session: { inputSources: Iterable<XRInputSourceLike> }; getJointPose?(joint: unknown, space: unknown): XRJointPoseLike | undefined }
interface XRSystemLike { isSessionSupported(mode: string): Promise<boolean>; requestSession(mode: string, init: object): Promise<unknown> }

export async function setupXr(button: HTMLButtonElement, workshop: Workshop, send: (msg: object) => void, xrOrigin: () => number[] | undefined): Promise<void> {
  const xr = (navigator as unknown as { xr?: XRSystemLike }).xr;
  const supported = xr ? await xr.isSessionSupported('immersive-vr').catch(() => false) : false;
  button.disabled = !supported;
  button.title = supported ? 'Your hands drive the virtual hands' : 'Needs a WebXR headset browser (hand tracking)';
  if (!xr || !supported) return;
  button.addEventListener('click', async () => {
    const session = await xr.requestSession('immersive-vr', { optionalFeatures: ['local-floor', 'hand-tracking'] });
    send({ type: 'drive', by: 'browser' });
    // The workstation (z up) into the XR space (y up): the inverse of the server's map.
    const o = xrOrigin() ?? [0, 0.55, -1.05];
    const toXr = new THREE.Matrix4().set(-1, 0, 0, 0, 0, 0, 1, 0, 0, 1, 0, 0, 0, 0, 0, 1);
    workshop.world.matrixAutoUpdate = false;
    workshop.world.matrix.copy(toXr.multiply(new THREE.Matrix4().makeTranslation(-o[0], -o[1], -o[2])));
    const renderer = workshop.renderer;
    renderer.xr.enabled = true;
    renderer.xr.setReferenceSpaceType('local-floor');
    await renderer.xr.setSession(session as XRSession);
    renderer.setAnimationLoop((_time, frame) => {
      const f = frame as unknown as XRFrameLike | undefined;
      const space = renderer.xr.getReferenceSpace();
      if (f && space && f.getJointPose) {
        for (const source of f.session.inputSources) {
          if (!source.hand || (source.handedness !== 'right' && source.handedness !== 'left')) continue;
          const joints: number[][] = [];
          for (const name of JOINTS) {
            const pose = f.getJointPose(source.hand.get(name), space);
            if (!pose) break;
            const { position: p, orientation: q } = pose.transform;
            joints.push([p.x, p.y, p.z, q.x, q.y, q.z, q.w]);
          }
          if (joints.length === JOINTS.length) send({ type: 'xr_hand', hand: source.handedness, joints });
        }
      }
      workshop.render();
    });
  });
}
