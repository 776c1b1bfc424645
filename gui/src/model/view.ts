// The canvas camera (zoom and pan like a map) and RAFCON's level-of-detail rules in screen pixels.
import type { LNode } from './layout';
import type { Pt } from './meta';

export interface Camera {
  /** canvas coordinate shown at the viewport's top-left */
  x: number;
  y: number;
  /** screen pixels per canvas unit */
  zoom: number;
}

export const MIN_ZOOM = 0.0001;
export const MAX_ZOOM = 100000;

export function toScreen(c: Camera, p: Pt): Pt {
  return { x: (p.x - c.x) * c.zoom, y: (p.y - c.y) * c.zoom };
}

export function toWorld(c: Camera, p: Pt): Pt {
  return { x: c.x + p.x / c.zoom, y: c.y + p.y / c.zoom };
}

/** Zooms by `factor` keeping the canvas point under the screen point `at` fixed (mouse-wheel zoom). */
export function zoomAt(c: Camera, at: Pt, factor: number): Camera {
  const zoom = Math.min(MAX_ZOOM, Math.max(MIN_ZOOM, c.zoom * factor));
  const w = toWorld(c, at);
  return { zoom, x: w.x - at.x / zoom, y: w.y - at.y / zoom };
}

/** Wheel notches as RAFCON counts them: ×1/0.9 per notch up, ×0.9 per notch down. */
export function wheelFactor(deltaY: number): number {
  const notches = Math.max(-10, Math.min(10, -deltaY / 100));
  return Math.pow(1 / 0.9, notches);
}

export function pan(c: Camera, dxScreen: number, dyScreen: number): Camera {
  return { ...c, x: c.x - dxScreen / c.zoom, y: c.y - dyScreen / c.zoom };
}

/** Fits a canvas rectangle into a viewport with a 4 % margin and centres it (focus on a state). */
export function fitRect(x: number, y: number, w: number, h: number, vw: number, vh: number, margin = 0.04): Camera {
  const zoom = Math.min(MAX_ZOOM, Math.max(MIN_ZOOM, Math.min((vw * (1 - 2 * margin)) / w, (vh * (1 - 2 * margin)) / h)));
  return { zoom, x: x + w / 2 - vw / 2 / zoom, y: y + h / 2 - vh / 2 / zoom };
}

/** Level of detail (rafcon-gui-layout.md 4.12): a non-root state is drawn when min(W, H)·zoom ≥ 5 px. */
export const LOD_STATE_PX = 5;
export const LOD_NAME_PX = 10;
export const LOD_PORT_PX = 4;

export function stateVisible(n: LNode, zoom: number): boolean {
  return n.parent === null || Math.min(n.w, n.h) * zoom >= LOD_STATE_PX;
}

export function nameVisible(n: LNode, zoom: number): boolean {
  return Math.min(n.nameSize.x, n.nameSize.y) * zoom >= LOD_NAME_PX;
}

export function portsVisible(n: LNode, zoom: number): boolean {
  return n.bw * zoom >= LOD_PORT_PX;
}

/** Whether a node's rectangle intersects the visible canvas rectangle (culling). */
export function intersects(n: LNode, vx0: number, vy0: number, vx1: number, vy1: number): boolean {
  return n.x <= vx1 && n.y <= vy1 && n.x + n.w >= vx0 && n.y + n.h >= vy0;
}
