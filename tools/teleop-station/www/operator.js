// The operator's page (paper §3.1): force bars with the 2 N and 7 N marks, the virtual hand, the
// rig's state, the camera, and the commands.
'use strict';
(async () => {
  const $ = (id) => document.getElementById(id);
  const cfg = (await station.api('/api/config')).answer;
  const full = cfg.force_full_scale_n;

  // The bars: a fill, the marks, the value. Heights are fractions of the bar's full scale.
  const bars = ['f1', 'f2', 'f3', 'fm'].map((k) => {
    const bar = $('bar-' + k);
    const fill = document.createElement('div'); fill.className = 'fill'; bar.appendChild(fill);
    for (const n of cfg.marks_n) {
      const m = document.createElement('div');
      m.className = 'mark'; m.dataset.n = n; m.style.bottom = (100 * n / full) + '%';
      m.innerHTML = '<span>' + n + ' N</span>';
      bar.appendChild(m);
    }
    const value = document.createElement('div'); value.className = 'value'; bar.appendChild(value);
    return { bar, fill, value };
  });
  const showForce = (b, f, tns) => {
    const ok = typeof f === 'number' && isFinite(f);
    const frac = ok ? Math.min(Math.max(f / full, 0), 1) : 0;
    b.fill.style.height = (100 * frac) + '%';
    b.value.textContent = ok ? f.toFixed(2) + ' N' : '–';
    b.bar.dataset.value = ok ? f : '';
    b.bar.dataset.tNs = tns === undefined || tns === null ? '' : String(tns);
  };

  if (cfg.camera) {
    const img = document.createElement('img'); img.src = cfg.camera; img.alt = 'slave camera';
    $('camera').textContent = ''; $('camera').className = ''; $('camera').appendChild(img);
    // teleop-camera answers 503 "no camera: WHY" without a device, and ends the stream when the
    // device goes away: the panel says so, and tries again every 5 s
    img.onerror = () => {
      $('camera').className = 'no-camera'; img.style.display = 'none';
      if (!$('camera-why')) { const d = document.createElement('div'); d.id = 'camera-why'; $('camera').appendChild(d); }
      $('camera-why').textContent = 'no camera (' + cfg.camera + ' unavailable)';
      setTimeout(() => { img.style.display = ''; $('camera').className = ''; img.src = cfg.camera + (cfg.camera.includes('?') ? '&' : '?') + 't=' + Date.now(); }, 5000);
    };
    img.onload = () => { if ($('camera-why')) $('camera-why').remove(); };
  }

  // The hand, top view: F1 and F2 turn with the spread, F3 is fixed; a finger's flexion shortens it.
  const bases = [[-22, -30, -1], [22, -30, 1], [0, 38, 0]];
  const drawFinger = (i, q, spread, contact) => {
    const g = $('finger-' + (i + 1));
    const [bx, by, side] = bases[i];
    const out = i === 2 ? Math.PI / 2 : -Math.PI / 2 + side * spread / 2;  // outward direction
    const l1 = 62 * Math.cos(q), l2 = 46 * Math.cos(q * 4 / 3);  // distal coupled to the proximal
    const x1 = bx + l1 * Math.cos(out), y1 = by + l1 * Math.sin(out);
    const x2 = x1 + l2 * Math.cos(out), y2 = y1 + l2 * Math.sin(out);
    g.querySelector('polyline').setAttribute('points', `${bx},${by} ${x1.toFixed(1)},${y1.toFixed(1)} ${x2.toFixed(1)},${y2.toFixed(1)}`);
    const tip = g.querySelector('circle'); tip.setAttribute('cx', x2.toFixed(1)); tip.setAttribute('cy', y2.toFixed(1));
    g.classList.toggle('contact', !!contact);
    g.dataset.q = q;
  };
  $('toggle-hand').onclick = () => {
    const hidden = !$('hand').classList.contains('hidden');
    $('hand').classList.toggle('hidden', hidden);
    $('hand-hidden').classList.toggle('hidden', !hidden);
    $('toggle-hand').textContent = hidden ? 'show hand' : 'hide hand';
  };

  // The participant's part of the procedure: the training object's name and picture, the answer
  // buttons (Exp. 2: the objects in the screen's order of stiffness, Fig. 9; Exp. 1: first/second).
  const showParticipant = (proc) => {
    const p = proc && !proc.done ? proc.presentation : null;
    $('pp-what').textContent = !proc ? 'no session' : proc.done ? 'thank you: the session is over'
      : p.phase === 'staircase' ? (p.interval === 1 ? 'first object: grasp it' : 'second object: grasp it, then answer: which felt stiffer?')
      : p.phase === 'training' ? 'training: grasp the object ' + (p.grasps > 0 ? p.grasps + ' times' : '')
      : p.phase === 'training-test' ? 'test: grasp the object, then answer which it is' : 'grasp the object, then answer which it is';
    $('pp-what').dataset.phase = p ? p.phase : '';
    const labelled = !!(p && p.labelled);
    $('pp-picture').classList.toggle('hidden', !labelled);
    if (labelled && $('pp-name').textContent !== p.object) { $('pp-img').src = 'object-' + p.object + '.svg'; $('pp-name').textContent = p.object; }
    $('pp-order').classList.toggle('hidden', !(p && p.phase === 'identification'));
    station.answerButtons($('pp-answers'), proc, 'pp-answer-', ({ status, answer }) => {
      $('pp-status').textContent = status === 200 ? 'answer recorded' : 'not recorded: ' + answer.error;
      if (status === 200) $('pp-status').dataset.trial = answer.trial.trial;
    });
  };

  const onFrame = (f) => {
    const m = f.master, s = f.slave;
    const mf = (m && m.f) || [], tns = m ? m.t_ns : null;
    for (let i = 0; i < 3; ++i) showForce(bars[i], mf[i], tns);
    showForce(bars[3], m ? m.f_m : null, tns);
    document.body.dataset.frameSeq = f.seq;
    showParticipant(f.session ? f.session.procedure : null);

    let q = null, spread = 0, contact = [false, false, false], source = 'no hand data';
    if (s && s.live && s.q) { q = s.q; spread = s.q_spread || 0; contact = s.contact || contact; source = 'measured joint angles (slave)'; }
    else if (m && m.live && m.slave_q && m.slave_q[0] !== null) { q = m.slave_q.slice(0, 3); spread = m.slave_q[3] || 0; contact = m.contact || contact; source = 'measured joint angles (as the master received them)'; }
    else if (m && m.live && m.targets) { q = m.targets.slice(0, 3); spread = m.targets[3] || 0; contact = m.contact || contact; source = "master's targets (no slave telemetry here)"; }
    if (q) for (let i = 0; i < 3; ++i) drawFinger(i, q[i] || 0, spread, contact[i]);
    $('hand-source').textContent = source;

    const link = f.link ? f.link.state : '?';
    $('st-link').textContent = link;
    $('st-precontact').textContent = m && m.precontact ? m.precontact : '–';
    $('st-abort').textContent = m && m.abort ? m.abort : '–';
    $('st-ks').textContent = m && m.ks_paper !== null && m.ks_paper !== undefined
      ? station.fmt(m.ks_paper, 0) + ' (confidence ' + station.fmt(m.ks_confidence, 2) + ')' : 'not known yet';
    $('st-kp').textContent = station.fmt(m && m.k_p_deg_per_m, 0, 'deg/m');
    $('st-mapping').textContent = f.mapping || 'not known yet';
    $('st-dropped').textContent = f.you ? f.you.dropped : 0;
    const conn = $('conn');
    conn.textContent = m && m.live ? 'master live, link ' + link : 'no master box: ' + ((m && m.status) || '?');
    conn.className = 'pill ' + (m && m.live && link === 'up' ? 'up' : 'down');
  };
  station.connect(onFrame, (open) => { if (!open) { $('conn').textContent = 'station not reachable'; $('conn').className = 'pill down'; } });

  // Commands: through the station to the box's command channel; the acknowledgement is shown.
  // The line shows the answer to the newest command: an older one answered later is not shown.
  let sent = 0;
  const send = async (cmd) => {
    const mine = ++sent;
    $('ack').textContent = 'sending ' + JSON.stringify(cmd);
    $('ack').className = 'ack';
    const { status, answer } = await station.api('/api/command', cmd);
    if (mine !== sent) return;
    $('ack').textContent = station.describe(status, answer);
    $('ack').className = 'ack ' + (status === 200 ? 'accepted' : 'refused');
    $('ack').dataset.status = status;
    $('ack').dataset.seq = answer.seq === undefined ? '' : answer.seq;
  };
  for (const b of document.querySelectorAll('button[data-command]')) b.onclick = () => send(JSON.parse(b.dataset.command));
  $('cmd-kp').onclick = () => send({ command: 'kp', value: Number($('kp-value').value) });
  $('cmd-object').onclick = () => send({ command: 'object', value: $('object-name').value });
})();
