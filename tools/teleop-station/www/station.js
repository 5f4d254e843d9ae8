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
  return { api, describe, connect, fmt };
})();
