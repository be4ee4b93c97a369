// Preset scenarios, in the scenario format of docs/method.md §10 (pixel coordinates, 64 x 64).
// The page hands them to the wasm parser like any imported file.

export const PRESETS = [
  {
    id: 'paper-one-goal',
    label: 'Paper: one goal',
    scenario: {
      name: 'paper-one-goal', size: 64,
      obstacles: [{ rect: [10, 10, 20, 22] }, { rect: [38, 28, 18, 24] }, { rect: [14, 44, 16, 12] }],
      goals: [[50, 12]],
      particles: 3000, seed: 1,
    },
  },
  {
    id: 'paper-two-goals',
    label: 'Paper: two goals',
    scenario: {
      name: 'paper-two-goals', size: 64,
      obstacles: [{ rect: [18, 16, 26, 12] }, { rect: [6, 36, 16, 12] }, { rect: [34, 38, 20, 18] }],
      goals: [[10, 56], [54, 10]],
      particles: 3000, seed: 2,
    },
  },
  {
    id: 'paper-unreachable',
    label: 'Paper: one goal made unreachable',
    scenario: {
      name: 'paper-unreachable', size: 64,
      obstacles: [{ rect: [22, 6, 14, 30] }, { rect: [8, 44, 18, 10] }, { rect: [44, 40, 16, 18] }],
      goals: [[12, 12], [52, 49]],
      particles: 3000, seed: 3,
    },
  },
  {
    id: 'maze',
    label: 'Maze',
    scenario: {
      name: 'maze', size: 64,
      obstacles: [
        { rect: [2, 20, 44, 3] }, { rect: [18, 41, 44, 3] },
        { rect: [30, 2, 3, 10] }, { rect: [24, 30, 3, 11] }, { rect: [40, 53, 3, 9] },
      ],
      goals: [[54, 55]],
      starts: { rect: [4, 4, 20, 12] },
      particles: 3000, seed: 4,
    },
  },
  {
    id: 'narrow-door',
    label: 'Narrow door',
    scenario: {
      name: 'narrow-door', size: 64,
      obstacles: [{ rect: [30, 0, 4, 28] }, { rect: [30, 35, 4, 29] }],
      goals: [[52, 32]],
      starts: { rect: [4, 4, 20, 56] },
      particles: 3000, seed: 5,
    },
  },
  {
    id: 'sealed-room',
    label: 'Sealed room',
    scenario: {
      name: 'sealed-room', size: 64,
      obstacles: [{ rect: [36, 34, 28, 3] }, { rect: [36, 34, 3, 30] }, { rect: [14, 14, 14, 8] }],
      goals: [[14, 40], [52, 50]],
      starts: { rect: [4, 4, 56, 26] },
      particles: 3000, seed: 6,
    },
  },
  {
    // The presentation's map (js/present.js): a wall between the start region and the goal,
    // with a door near the bottom, far from the straight line to the goal.
    id: 'present-door',
    label: 'Wall with a side door',
    scenario: {
      name: 'present-door', size: 64,
      obstacles: [{ rect: [30, 0, 4, 46] }, { rect: [30, 53, 4, 11] }],
      goals: [[50, 16]],
      starts: { rect: [4, 4, 20, 56] },
      particles: 3000, seed: 7,
    },
  },
];

export const DEFAULT_PRESET = 'sealed-room';

export function presetById(id) {
  return PRESETS.find((p) => p.id === id) || null;
}
