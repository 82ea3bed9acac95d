// Copy buttons (class ls-copy, id copy-<box>) copy their text box's value and say so beside the
// button for a moment: "Copied", or, when the browser refuses the clipboard (a page served over
// plain HTTP has no clipboard API; a user may deny it), what to do instead. The old copy command
// is tried before giving up, on a hidden text area (the page's boxes are read-only).
() => {
  const SHOWN_MS = 2000;
  const REFUSED_MS = 8000;
  const say = (button, text, ms) => {
    let note = button.nextElementSibling;
    if (!note || !note.classList.contains("ls-copy-note")) {
      note = document.createElement("span");
      note.className = "ls-copy-note";
      note.setAttribute("role", "status");
      button.after(note);
    }
    note.textContent = text;
    clearTimeout(note.lsTimer);
    note.lsTimer = setTimeout(() => note.remove(), ms);
  };
  const commandCopy = (text) => {
    const area = document.createElement("textarea");
    area.value = text;
    area.setAttribute("readonly", "");
    area.style.position = "fixed";
    area.style.opacity = "0";
    document.body.append(area);
    area.select();
    let done = false;
    try {
      done = document.execCommand("copy");
    } catch (e) {
      done = false;
    }
    area.remove();
    return done;
  };
  const copy = async (text) => {
    try {
      await navigator.clipboard.writeText(text);
      return true;
    } catch (e) {
      return commandCopy(text);
    }
  };
  document.addEventListener("click", async (ev) => {
    const button = ev.target instanceof Element ? ev.target.closest(".ls-copy") : null;
    if (!button || !button.id.startsWith("copy-")) return;
    const name = button.id.slice("copy-".length);
    const box = document.querySelector(`#${name} textarea, #${name} input`);
    if (!box || !box.value) {
      say(button, "Nothing to copy yet: run first.", SHOWN_MS);
    } else if (await copy(box.value)) {
      say(button, "Copied", SHOWN_MS);
    } else {
      say(button, "The browser refused the clipboard: select the text in the box above and copy it (Ctrl+C).", REFUSED_MS);
    }
  });
}
