// Decay curves C*(t) of the simulated configurations, side by side on one 2D canvas (no chart library).

export const PALETTE = ["#2f6fdb", "#e5484d", "#2f9e44", "#d97706", "#7c3aed", "#0891b2", "#be185d", "#4b5563"];

export function drawDecay(canvas, curves) {
  const ctx = canvas.getContext("2d");
  const w = canvas.width, h = canvas.height;
  const left = 34, right = 8, top = 8, bottom = 26;
  ctx.clearRect(0, 0, w, h);
  ctx.fillStyle = "#fff";
  ctx.fillRect(0, 0, w, h);
  ctx.font = "10px DejaVu Sans, sans-serif";
  ctx.strokeStyle = "#c4cdd5";
  ctx.fillStyle = "#52606d";
  const tMax = Math.max(1, ...curves.map((c) => c.time_s[c.time_s.length - 1] || 0));
  const x = (t) => left + (t / tMax) * (w - left - right);
  const y = (c) => top + (1 - Math.min(1, Math.max(0, c))) * (h - top - bottom);
  ctx.beginPath();
  for (const c of [0, 0.25, 0.5, 0.75, 1]) { ctx.moveTo(left, y(c)); ctx.lineTo(w - right, y(c)); ctx.fillText(c.toFixed(2), 2, y(c) + 3); }
  ctx.stroke();
  for (const t of [0, 0.5, 1]) ctx.fillText(`${Math.round(t * tMax)} s`, x(t * tMax) - (t ? 18 : 0), h - 12);
  ctx.fillText("volume-average C* against time", left + 40, h - 2);
  if (!curves.length) { ctx.fillText("Simulate a configuration to see its decay curve", left + 6, top + 40); return; }
  curves.forEach((curve, k) => {
    ctx.strokeStyle = curve.colour || PALETTE[k % PALETTE.length];
    ctx.lineWidth = 1.6;
    ctx.beginPath();
    curve.time_s.forEach((t, i) => (i ? ctx.lineTo(x(t), y(curve.c_star[i])) : ctx.moveTo(x(t), y(curve.c_star[i]))));
    ctx.stroke();
    ctx.fillStyle = ctx.strokeStyle;  // legend: a swatch (identifies a curve another one overlaps) and the name
    ctx.fillRect(w - right - 104, top + 5 + 12 * k, 10, 6);
    ctx.fillText(curve.name, w - right - 90, top + 12 + 12 * k);
  });
  ctx.lineWidth = 1;
}
