// The experimenter's page: start or resume a session, be led through its procedure (the station
// sets the rig for each presentation; the page says what to place and records the answers), and
// watch the rig and every acknowledgement. A manual session records trials by hand instead.
'use strict';
(() => {
  const $ = (id) => document.getElementById(id);
  const log = (line) => { $('log').textContent += new Date().toISOString().slice(11, 23) + ' ' + line + '\n'; $('log').scrollTop = 1e9; };
  let session = null, trialStart = Date.now();

  const showSession = (s) => {
    session = s;
    $('session-status').textContent = s ? `open: ${s.dir} (${s.trials} trials, seed ${s.seed}, ${s.experiment})` : 'no session open';
    $('session-status').dataset.trials = s ? s.trials : '';
    $('trial-panel').classList.toggle('hidden', !(s && s.manual));
  };
  station.api('/api/session').then(({ answer }) => showSession(answer && answer.dir ? answer : null));

  $('session-start').onclick = async () => {
    const params = {
      participant: $('participant').value, experiment: $('experiment').value, seed: Number($('seed').value),
      mapping_order: $('mapping-order').value.split(','),
    };
    if (params.experiment === 'exp1') params.object = $('exp1-object').value;
    if ($('manual').checked) params.manual = true;
    const { status, answer } = await station.api('/api/session/start', params);
    if (status === 200) { showSession(answer); trialStart = Date.now(); log('session ' + answer.dir); } else log('session refused: ' + answer.error);
  };
  $('session-end').onclick = async () => {
    const { status, answer } = await station.api('/api/session/end', {});
    log(status === 200 ? 'session ended: ' + answer.dir : 'end refused: ' + answer.error);
    if (status === 200) showSession(null);
  };
  $('proc-next').onclick = async () => {
    $('proc-next').disabled = true;
    const { status, answer } = await station.api('/api/session/next', {});
    if (status !== 200) log('next refused: ' + answer.error);
  };
  const answered = ({ status, answer }) => {
    if (status === 200) {
      const t = answer.trial;
      $('proc-status').textContent = `trial ${t.trial} recorded: ${t.object} -> ${t.answer} (${t.correct ? 'right' : 'wrong'})`;
      if (session) session.trials = t.trial, showSession(session);
      log('trial ' + t.trial + ' recorded');
    } else { $('proc-status').textContent = 'not recorded: ' + answer.error; log('answer refused: ' + answer.error); }
  };
  $('trial-record').onclick = async () => {
    const num = (id) => $(id).value === '' ? null : Number($(id).value);
    const row = {
      phase: $('t-phase').value, block: Number($('t-block').value), mapping: $('t-mapping').value,
      object: $('t-object').value, answer: $('t-answer').value,
      kp_reference_deg_per_m: num('t-kpref'), kp_comparison_deg_per_m: num('t-kpcmp'),
      t_start_unix_ns: trialStart * 1e6, correct: $('t-object').value === $('t-answer').value ? 1 : 0,
    };
    const { status, answer } = await station.api('/api/session/trial', row);
    if (status === 200) {
      $('trial-status').textContent = `trial ${answer.trial} recorded: ${answer.object} -> ${answer.answer}`;
      if (session) showSession(Object.assign(session, { trials: answer.trial }));
      trialStart = Date.now();
    } else $('trial-status').textContent = 'not recorded: ' + answer.error;
    log((status === 200 ? 'trial ' + answer.trial : 'trial refused: ' + answer.error));
  };

  const showProcedure = (proc) => {
    $('proc-what').textContent = session ? station.describePresentation(proc) : 'no session open';
    const p = proc && !proc.done ? proc.presentation : null;
    $('proc-what').dataset.phase = p ? p.phase : (proc && proc.done ? 'done' : '');
    $('proc-what').dataset.step = proc ? proc.step : '';
    $('proc-place').textContent = p ? p.object : '–';
    $('proc-place').dataset.object = p ? p.object : '';
    $('proc-setting').textContent = p ? p.mapping + (p.mapping === 'constant' ? ', ' + station.fmt(p.kp_deg_per_m, 0, 'deg/m') : ', k_p from the pre-contact\'s K_s') : '–';
    $('proc-rig').textContent = proc && proc.rig.length ? proc.rig.map((c) =>
      (c.text || c.command.command) + ': ' + (c.status === 'sent' ? 'sent' : c.status === 200 ? 'accepted' : c.reason || ('HTTP ' + c.status))).join('; ') : '–';
    const nextAllowed = !!(p && p.choices.length === 0);
    if ($('proc-next').dataset.step !== String(proc ? proc.step : '')) $('proc-next').disabled = !nextAllowed;
    $('proc-next').dataset.step = proc ? proc.step : '';
    if (!nextAllowed) $('proc-next').disabled = true;
    station.answerButtons($('proc-answers'), proc, 'answer-', answered);
  };

  const seen = {};
  station.connect((f) => {
    const m = f.master || {};
    $('st-link').textContent = f.link ? f.link.state : '?';
    $('st-precontact').textContent = m.precontact || '–';
    $('st-ks').textContent = m.ks_paper === undefined || m.ks_paper === null ? 'not known yet' : station.fmt(m.ks_paper, 0);
    $('st-kp').textContent = station.fmt(m.k_p_deg_per_m, 0, 'deg/m');
    $('st-mapping').textContent = f.mapping || 'not known yet';
    $('conn').textContent = m.live ? 'master live' : 'no master box';
    $('conn').className = 'pill ' + (m.live ? 'up' : 'down');
    if (session && f.session && f.session.trials !== session.trials) session.trials = f.session.trials, showSession(session);
    showProcedure(f.session ? f.session.procedure : null);
    for (const box of ['master', 'slave']) {
      const a = f.last_ack && f.last_ack[box];
      if (a && seen[box] !== a.seq) { seen[box] = a.seq; log(box + ' ack ' + a.seq + ': ' + a.command + ' ' + a.reason); }
    }
  }, (open) => { if (!open) { $('conn').textContent = 'station not reachable'; $('conn').className = 'pill down'; } });
})();
