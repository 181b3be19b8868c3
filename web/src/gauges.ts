// The risk index's gauges (R, M, E, P on their bands, as the thesis's Fig. V.121) and a
// scrolling timeline of R with the trial's events and trips.
import type { Band, Risk, TrialEvent, Trip } from './protocol';

interface Gauge { key: 'r' | 'm' | 'e' | 'p'; title: string; bands: Band[]; lo: number; hi: number; value: HTMLElement; band: HTMLElement; needle: HTMLElement }

/** Position of a value on a log-scaled bar, 0 … 1. */
function place(v: number, lo: number, hi: number): number {
  const x = (Math.log10(Math.max(v, lo)) - Math.log10(lo)) / (Math.log10(hi) - Math.log10(lo));
  return Math.min(1, Math.max(0, x));
}

export class Gauges {
  private gauges: Gauge[] = [];

  constructor(private root: HTMLElement) {}

  build(hrn: Band[], factor: Band[]): void {
    this.root.innerHTML = '<h3>Risk index (HRN): R = M × E × P</h3>';
    const specs: [Gauge['key'], string, Band[], number, number][] = [
      ['r', 'R — global', hrn, 0.03, 3000],
      ['m', 'M — machine', hrn, 0.03, 3000],
      ['e', 'E — environment', factor, 0.1, 10],
      ['p', 'P — operator', factor, 0.1, 10],
    ];
    this.gauges = specs.map(([key, title, bands, lo, hi]) => {
      const el = document.createElement('div');
      el.className = 'gauge';
      el.id = `gauge-${key}`;
      el.innerHTML = `<div class="label"><span>${title}</span><span><b class="value" id="gauge-${key}-value">—</b> <span class="band" id="gauge-${key}-band"></span></span></div><div class="bar"></div>`;
      const bar = el.querySelector('.bar') as HTMLElement;
      let from = lo;
      for (const b of bands) {
        const upper = b.upper ?? hi;
        const span = document.createElement('span');
        span.style.background = b.colour;
        span.style.width = `${100 * (place(upper, lo, hi) - place(from, lo, hi))}%`;
        span.title = `${b.name}: up to ${b.upper ?? '∞'}`;
        bar.appendChild(span);
        from = upper;
      }
      const needle = document.createElement('div');
      needle.className = 'needle';
      bar.appendChild(needle);
      this.root.appendChild(el);
      return { key, title, bands, lo, hi, value: el.querySelector('.value') as HTMLElement, band: el.querySelector('.band') as HTMLElement, needle };
    });
  }

  show(risk: Risk | undefined): void {
    if (!risk) return;
    const bands: Record<Gauge['key'], string> = { r: risk.r_band, m: risk.m_band, e: risk.e_band, p: risk.p_band };
    for (const g of this.gauges) {
      const v = risk[g.key];
      g.value.textContent = v.toPrecision(4);
      g.value.dataset.value = String(v);
      g.band.textContent = bands[g.key];
      g.needle.style.left = `calc(${100 * place(v, g.lo, g.hi)}% - 1px)`;
    }
  }
}

/** R over the last 30 s of simulated time, log scale, with event and trip marks. */
export class Timeline {
  private samples: [number, number][] = [];
  private marks: { t: number; colour: string }[] = [];
  private readonly window = 30;

  constructor(private canvas: HTMLCanvasElement, private bands: Band[] = []) {}

  reset(bands: Band[]): void {
    this.samples = [];
    this.marks = [];
    this.bands = bands;
  }

  add(t: number, r: number): void {
    const last = this.samples[this.samples.length - 1];
    if (last && t < last[0]) this.samples = [];
    this.samples.push([t, r]);
    while (this.samples.length > 0 && this.samples[0][0] < t - this.window) this.samples.shift();
  }

  setMarks(events: TrialEvent[], trips: Trip[]): void {
    this.marks = [
      ...events.map((e) => ({ t: e.started_s, colour: e.kind === 'injury' ? '#ef4444' : '#f59e0b' })),
      ...trips.map((t) => ({ t: t.detected_s, colour: '#3b82f6' })),
    ];
  }

  draw(): void {
    const c = this.canvas.getContext('2d');
    if (!c) return;
    const { width: w, height: h } = this.canvas;
    const lo = 0.03;
    const hi = 3000;
    const y = (v: number) => h - h * place(v, lo, hi);
    c.clearRect(0, 0, w, h);
    let from = lo;
    for (const b of this.bands) {
      const upper = b.upper ?? hi;
      c.fillStyle = b.colour + '55';
      c.fillRect(0, y(upper), w, y(from) - y(upper));
      from = upper;
    }
    const end = this.samples.length ? this.samples[this.samples.length - 1][0] : 0;
    const start = Math.max(0, end - this.window);
    const x = (t: number) => ((t - start) / this.window) * w;
    for (const m of this.marks) {
      if (m.t < start) continue;
      c.strokeStyle = m.colour;
      c.lineWidth = 2;
      c.beginPath();
      c.moveTo(x(m.t), 0);
      c.lineTo(x(m.t), h);
      c.stroke();
    }
    c.strokeStyle = '#f8fafc';
    c.lineWidth = 1.5;
    c.beginPath();
    this.samples.forEach(([t, r], k) => (k === 0 ? c.moveTo(x(t), y(r)) : c.lineTo(x(t), y(r))));
    c.stroke();
  }
}
