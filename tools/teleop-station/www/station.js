// Shared by both pages: the token, the API, the WebSocket of frames (reconnecting).
'use strict';
const station = (() => {
  const token = new URLSearchParams(location.search).get('token');
  const headers = token ? { Authorization: 'Bearer ' + token } : {};

  async function api(path, body) {
    const init = body === undefined ? { headers } : { method: 'POST', headers, body: JSON.stringify(body) };
    const r = await fetch(path, init);
    let answer;
    try { answer = await r.json(); } catch (e) { answer = { error: 'not JSON: HTTP ' + r.status }; }
    return { status: r.status, answer };
  }

  // One line for an answer of POST /api/command: the box's acknowledgement or why there is none.
  function describe(status, a) {
    if (a && a.seq !== undefined && a.reason !== undefined) {
      let s = (a.box || '') + ' ' + a.reason + ': ' + (a.text || a.command) + ' (command ' + a.seq + ')';
      if (a.hint) s += ': ' + a.hint;
      return s;
    }
    return 'HTTP ' + status + ': ' + ((a && a.error) || '?');
  }

  // Calls onFrame(frame) for every frame; onState(open) when the socket opens or closes.
  function connect(onFrame, onState) {
    const url = (location.protocol === 'https:' ? 'wss://' : 'ws://') + location.host + '/ws' + (token ? '?token=' + encodeURIComponent(token) : '');
    let delay = 250;
    const open = () => {
      const ws = new WebSocket(url);
      ws.onopen = () => { delay = 250; onState(true); };
      ws.onmessage = (e) => {
        let m;
        try { m = JSON.parse(e.data); } catch (err) { return; }
        if (m.type === 'frame') onFrame(m);
      };
      ws.onclose = () => { onState(false); setTimeout(open, delay); delay = Math.min(delay * 2, 4000); };
    };
    open();
  }

  const fmt = (x, digits, unit) => (typeof x === 'number' && isFinite(x)) ? x.toFixed(digits) + (unit ? ' ' + unit : '') : '–';

  // The procedure's answer buttons into `box` (rebuilt only when the presentation changes): one
  // per choice, id PREFIX + choice; a click posts the answer. Returns true when they were rebuilt.
  function answerButtons(box, proc, prefix, onDone) {
    const p = proc && !proc.done ? proc.presentation : null;
    const key = p ? proc.step + ':' + p.choices.join(',') : '';
    if (box.dataset.key === key) return false;
    box.dataset.key = key;
    box.textContent = '';
    for (const c of (p ? p.choices : [])) {
      const b = document.createElement('button');
      b.type = 'button'; b.id = prefix + c; b.className = 'answer'; b.dataset.answer = c;
      if (p.phase !== 'staircase') {
        const img = document.createElement('img'); img.src = 'object-' + c + '.svg'; img.alt = ''; img.onerror = () => img.remove();
        b.appendChild(img); b.appendChild(document.createElement('br'));
      }
      b.appendChild(document.createTextNode(c));
      b.onclick = async () => {
        for (const o of box.querySelectorAll('button')) o.disabled = true;
        const r = await api('/api/session/answer', { answer: c });
        onDone(r);
      };
      box.appendChild(b);
    }
    return true;
  }
  // One line for a presentation: what the participant does now.
  function describePresentation(proc) {
    if (!proc) return 'no procedure (manual session or none open)';
    if (proc.done) return 'the procedure is over: end the session';
    const p = proc.presentation;
    const grasps = p.grasps > 0 ? p.grasps + ' grasps' : 'grasps until sure';
    if (p.phase === 'staircase') return `staircase trial ${proc.staircase.trials + 1}, presentation ${p.interval} of 2 (${grasps})`;
    if (p.phase === 'training') return `training (block ${p.block}, ${p.mapping}): ${p.object}, ${grasps}, picture shown`;
    if (p.phase === 'training-test') return `training test (block ${p.block}, ${p.mapping}, round ${proc.training_round}): which of the two?`;
    return `identification (block ${p.block}, ${p.mapping}): which of the four?`;
  }
  return { api, describe, connect, fmt, answerButtons, describePresentation };
})();
