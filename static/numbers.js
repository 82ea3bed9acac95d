// The page's number boxes show what will run: a value typed outside a control's range, or between
// its steps, is brought to the nearest value the control takes (its min, max and step attributes)
// as soon as it is entered, so the box never shows 1000000 while 2000 runs, or 2.5 while 2 runs.
// (The seed box is left alone: a seed outside torch's range gets the server's one-line message.)
() => {
  const SELECTOR = "#steps input[type=number], #frames input[type=number], #fps input[type=number], #motion-settings input[type=number]";
  const decimals = (step) => (String(step).split(".")[1] || "").length;
  const fix = (box) => {
    const value = Number(box.value);
    if (box.value === "" || !Number.isFinite(value)) return false;
    const lo = box.min === "" ? -Infinity : Number(box.min);
    const hi = box.max === "" ? Infinity : Number(box.max);
    const step = Number(box.step) > 0 ? Number(box.step) : 0;
    let fixed = Math.min(hi, Math.max(lo, value));
    if (step) fixed = Math.min(hi, Math.max(lo, lo + Math.round((fixed - lo) / step) * step));
    fixed = Number(fixed.toFixed(decimals(box.step)));
    if (fixed === value) return false;
    box.value = String(fixed);
    return true;
  };
  const normalise = (ev) => {
    const box = ev.target;
    if (!(box instanceof HTMLInputElement) || !box.matches(SELECTOR)) return;
    if (fix(box)) box.dispatchEvent(new Event("input", { bubbles: true }));
  };
  document.addEventListener("change", normalise, true);
  document.addEventListener("blur", normalise, true);
  document.addEventListener("keydown", (ev) => { if (ev.key === "Enter") normalise(ev); }, true);
}
