// The experimenter's page (skeleton): start or resume a session, record trials by hand until the
// experiment logic drives them, and watch the rig and every acknowledgement.
'use strict';
(() => {
  const $ = (id) => document.getElementById(id);
  const log = (line) => { $('log').textContent += new Date().toISOString().slice(11, 23) + ' ' + line + '\n'; $('log').scrollTop = 1e9; };
  let session = null, trialStart = Date.now();

  const showSession = (s) => {
    session = s;
    $('session-status').textContent = s ? `open: ${s.dir} (${s.trials} trials, seed ${s.seed}, ${s.experiment})` : 'no session open';
    $('session-status').dataset.trials = s ? s.trials : '';
  };
  station.api('/api/session').then(({ answer }) => showSession(answer && answer.dir ? answer : null));

  $('session-start').onclick = async () => {
    const { status, answer } = await station.api('/api/session/start', {
      participant: $('participant').value, experiment: $('experiment').value, seed: Number($('seed').value),
      mapping_order: $('mapping-order').value.split(','),
    });
    if (status === 200) { showSession(answer); trialStart = Date.now(); log('session ' + answer.dir); } else log('session refused: ' + answer.error);
  };
  $('session-end').onclick = async () => {
    const { status, answer } = await station.api('/api/session/end', {});
    log(status === 200 ? 'session ended: ' + answer.dir : 'end refused: ' + answer.error);
    if (status === 200) showSession(null);
  };
  $('trial-record').onclick = async () => {
    const num = (id) => $(id).value === '' ? null : Number($(id).value);
    const row = {
      phase: $('t-phase').value, block: Number($('t-block').value), mapping: $('t-mapping').value,
      object: $('t-object').value, answer: $('t-answer').value,
      kp_reference_deg_per_m: num('t-kpref'), kp_comparison_deg_per_m: num('t-kpcmp'),
      t_start_unix_ns: trialStart * 1e6, correct: $('t-phase').value === 'training' ? -1 : ($('t-object').value === $('t-answer').value ? 1 : 0),
    };
    if (lastKs !== null) row.ks_paper = lastKs;
    const { status, answer } = await station.api('/api/session/trial', row);
    if (status === 200) {
      $('trial-status').textContent = `trial ${answer.trial} recorded: ${answer.object} -> ${answer.answer}`;
      if (session) showSession(Object.assign(session, { trials: answer.trial }));
      trialStart = Date.now();
    } else $('trial-status').textContent = 'not recorded: ' + answer.error;
    log((status === 200 ? 'trial ' + answer.trial : 'trial refused: ' + answer.error));
  };

  let lastKs = null;
  const seen = {};
  station.connect((f) => {
    const m = f.master || {};
    $('st-link').textContent = f.link ? f.link.state : '?';
    $('st-precontact').textContent = m.precontact || '–';
    lastKs = m.ks_paper === undefined ? null : m.ks_paper;
    $('st-ks').textContent = lastKs === null ? 'not known yet' : station.fmt(lastKs, 0);
    $('st-kp').textContent = station.fmt(m.k_p_deg_per_m, 0, 'deg/m');
    $('st-mapping').textContent = f.mapping || 'not known yet';
    $('conn').textContent = m.live ? 'master live' : 'no master box';
    $('conn').className = 'pill ' + (m.live ? 'up' : 'down');
    for (const box of ['master', 'slave']) {
      const a = f.last_ack && f.last_ack[box];
      if (a && seen[box] !== a.seq) { seen[box] = a.seq; log(box + ' ack ' + a.seq + ': ' + a.command + ' ' + a.reason); }
    }
  }, (open) => { if (!open) { $('conn').textContent = 'station not reachable'; $('conn').className = 'pill down'; } });
})();
