// After the SVG upload box (or a picked example) is read: a refusal is scrolled into view beside the
// upload box; a sketch loaded into the editor brings the editor and Run into view together when the
// window is tall enough for both, else the editor's top. Nothing moves when they are already in view.
() => {
  const reveal = () => {
    const refusal = document.querySelector("#upload-info .ls-error");
    if (refusal) {
      refusal.scrollIntoView({ block: "nearest" });
      return;
    }
    const editor = document.querySelector("#sketch-editor");
    const run = document.querySelector("#run");
    if (!editor || !run) return;
    const a = editor.getBoundingClientRect();
    const b = run.getBoundingClientRect();
    const top = Math.min(a.top, b.top);
    const bottom = Math.max(a.bottom, b.bottom);
    if (top >= 0 && bottom <= window.innerHeight) return;
    if (bottom - top <= window.innerHeight) {
      window.scrollBy({ top: top - (window.innerHeight - (bottom - top)) / 2 });
    } else {
      editor.scrollIntoView({ block: "start" });
    }
  };
  requestAnimationFrame(() => requestAnimationFrame(reveal)); // once the page shows the event's outputs
}
