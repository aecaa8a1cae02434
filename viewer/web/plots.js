// The strip of live plots under the view: altitude, roll and pitch, motor commands, each
// over the last WINDOW_S seconds of the first vehicle's samples up to the present time.
import { rollPitchOf } from '/ned.js';

const WINDOW_S = 20;
const COLOURS = ['#ef5350', '#66bb6a', '#42a5f5', '#ffca28', '#ab47bc', '#26c6da', '#8d6e63', '#bdbdbd'];

class Strip {
  constructor(canvas, title, range, series) {
    this.canvas = canvas;
    this.title = title;
    this.range = range; // [min, max] or null: fit to the data
    this.series = series; // sample -> values
    this.drawn = { points: 0, series: 0, last: null, t_s: null };
  }

  draw(samples, now) {
    const c = this.canvas;
    const w = c.width = c.clientWidth;
    const h = c.height = c.clientHeight;
    const g = c.getContext('2d');
    g.fillStyle = '#111';
    g.fillRect(0, 0, w, h);
    const shown = samples.filter(s => s.t_s > now - WINDOW_S && s.t_s <= now);
    const values = shown.map(s => this.series(s));
    let [lo, hi] = this.range ?? [Infinity, -Infinity];
    if (!this.range) {
      for (const vs of values) for (const v of vs) { lo = Math.min(lo, v); hi = Math.max(hi, v); }
      if (!(hi > lo)) { lo = (isFinite(lo) ? lo : 0) - 1; hi = lo + 2; }
      const pad = (hi - lo) * 0.1;
      lo -= pad; hi += pad;
    }
    const x = t => (t - (now - WINDOW_S)) / WINDOW_S * w;
    const y = v => h - 14 - (v - lo) / (hi - lo) * (h - 24);
    const lines = values.length ? values[0].length : 0;
    for (let k = 0; k < lines; k++) {
      g.strokeStyle = COLOURS[k % COLOURS.length];
      g.beginPath();
      shown.forEach((s, i) => {
        const px = x(s.t_s), py = y(values[i][k]);
        if (i === 0) g.moveTo(px, py); else g.lineTo(px, py);
      });
      g.stroke();
    }
    g.fillStyle = '#ccc';
    g.fillText(`${this.title}  [${lo.toFixed(1)} … ${hi.toFixed(1)}]`, 6, 12);
    // What was drawn, for the test hook: points per line, lines, the newest values and
    // the times of the oldest and newest points.
    this.drawn = { points: shown.length, series: lines, last: values.at(-1) ?? null,
                   t_s: shown.length ? [shown[0].t_s, shown.at(-1).t_s] : null };
  }
}

const DEG = 180 / Math.PI;

export class Plots {
  constructor() {
    this.strips = [
      new Strip(document.getElementById('plot-alt'), 'altitude above home, m', null,
                s => [-s.position_ned_m[2]]),
      new Strip(document.getElementById('plot-att'), 'roll (red), pitch (green), °', null,
                s => rollPitchOf(s.attitude).map(a => a * DEG)),
      new Strip(document.getElementById('plot-motors'), 'motor commands', [-0.05, 1.05],
                s => s.motors),
    ];
  }

  draw(samples, now) {
    for (const s of this.strips) s.draw(samples, now);
  }

  /** Each strip's title and what it drew last. */
  probe() {
    return this.strips.map(s => ({ title: s.title, ...s.drawn }));
  }
}
