#!/usr/bin/python3
"""Drives headless Chromium (Debian's chromium + chromium-driver, python3-selenium) through the
station's two pages for tests/station/test_station_browser.cpp, which judges what this reports:

  browser_check.py --url http://127.0.0.1:PORT --shots DIR --out RESULT.json [--ready FILE]

It reads what the page shows (never the telemetry: the suite compares), clicks, takes the
screenshots, and writes RESULT.json; exit 0 when every step ran, 1 with "error" set otherwise.
Waits poll the page's state with bounds, never a fixed sleep before a check."""
import argparse, json, sys, time, urllib.request
from selenium import webdriver
from selenium.webdriver.chrome.options import Options
from selenium.webdriver.chrome.service import Service
from selenium.webdriver.common.by import By
from selenium.webdriver.support.ui import Select

READ_BARS = """
const out = {};
for (const k of ['f1', 'f2', 'f3', 'fm']) {
  const bar = document.getElementById('bar-' + k), fill = bar.querySelector('.fill');
  const marks = {};
  for (const m of bar.querySelectorAll('.mark'))
    marks[m.dataset.n] = 1 - (m.offsetTop + m.offsetHeight) / bar.clientHeight;
  out[k] = { value: bar.dataset.value === '' ? null : Number(bar.dataset.value), t_ns: bar.dataset.tNs,
             text: bar.querySelector('.value').textContent, frac: fill.offsetHeight / bar.clientHeight,
             height_px: bar.clientHeight, marks };
}
return out;
"""


def wait(what, cond, bound_s=60.0, shown=None):
    end = time.monotonic() + bound_s
    while True:
        v = cond()
        if v:
            return v
        if time.monotonic() > end:
            raise RuntimeError('timed out (%g s) waiting for %s%s' % (bound_s, what, ' (' + shown() + ')' if shown else ''))
        time.sleep(0.02)


def text(d, id_):
    return d.find_element(By.ID, id_).text


def click_and_ack(d, button_id):
    before = d.find_element(By.ID, 'ack').get_attribute('data-seq') or ''
    d.find_element(By.ID, button_id).click()
    wait('the acknowledgement of ' + button_id,
         lambda: d.find_element(By.ID, 'ack').get_attribute('data-status') and
         not text(d, 'ack').startswith('sending') and
         (d.find_element(By.ID, 'ack').get_attribute('data-seq') or '') != before, 30)
    a = d.find_element(By.ID, 'ack')
    return {'text': a.text, 'status': int(a.get_attribute('data-status')), 'seq': a.get_attribute('data-seq')}


def step_of(d):
    return d.find_element(By.ID, 'proc-what').get_attribute('data-step') or ''


def exp2_session(d, a):
    """The experimenter (this window) and the participant (the operator page, a second one) through
    the procedure: "next" after each training presentation, the participant's answer buttons for
    the test and identification trials (right, except the second identification trial)."""
    exp = d.current_window_handle
    d.switch_to.new_window('window')  # a window of its own: a background tab may be throttled
    d.get(a.url + '/')
    op = d.current_window_handle
    d.switch_to.window(exp)
    answers, shown, identified = [], [], 0
    for _ in range(60):  # at most 10 rounds of three presentations, then five trials
        wait('a presentation', lambda: d.find_element(By.ID, 'proc-what').get_attribute('data-phase'), 30)
        phase = d.find_element(By.ID, 'proc-what').get_attribute('data-phase')
        if phase == 'done':
            break
        step, obj = step_of(d), d.find_element(By.ID, 'proc-place').get_attribute('data-object')
        if phase == 'training':
            d.switch_to.window(op)
            wait('the training object shown', lambda: d.find_element(By.ID, 'pp-picture').is_displayed() and text(d, 'pp-name') == obj, 30)
            shown.append({'object': obj, 'img': d.find_element(By.ID, 'pp-img').get_attribute('src'),
                          'img_loaded': d.execute_script("return document.getElementById('pp-img').naturalWidth > 0")})
            if len(shown) == 1:
                d.save_screenshot(a.shots + '/operator-training.png')
            d.switch_to.window(exp)
            wait('next enabled', lambda: d.find_element(By.ID, 'proc-next').is_enabled(), 30)
            if len(shown) == 1:
                d.save_screenshot(a.shots + '/experimenter.png')
            d.find_element(By.ID, 'proc-next').click()
        else:
            d.switch_to.window(op)
            wait('the answer buttons', lambda: d.find_elements(By.ID, 'pp-answer-' + obj), 30)
            buttons = [b.get_attribute('data-answer') for b in d.find_elements(By.CSS_SELECTOR, '#pp-answers button')]
            picture_hidden = not d.find_element(By.ID, 'pp-picture').is_displayed()
            answer = obj
            if phase == 'identification':
                identified += 1
                if identified == 1:
                    d.save_screenshot(a.shots + '/operator-identification.png')
                if identified == 2:
                    answer = [b for b in buttons if b != obj][0]
            d.find_element(By.ID, 'pp-answer-' + answer).click()
            wait('the answer recorded', lambda: d.find_element(By.ID, 'pp-status').get_attribute('data-trial') == str(len(answers) + 1), 60,
                 lambda: text(d, 'pp-status'))
            answers.append({'phase': phase, 'object': obj, 'answer': answer, 'choices': buttons, 'picture_hidden': picture_hidden})
            d.switch_to.window(exp)
        wait('the next presentation after step %s (%s, %s)' % (step, phase, obj), lambda: step_of(d) != step or
             d.find_element(By.ID, 'proc-what').get_attribute('data-phase') == 'done', 60,
             lambda: 'page: step %s %s; station: %s' % (step_of(d), text(d, 'proc-what'),
                                                     urllib.request.urlopen(a.url + '/api/session').read().decode()[-700:]))
    d.save_screenshot(a.shots + '/experimenter-done.png')
    return {'answers': answers, 'shown': shown, 'done': d.find_element(By.ID, 'proc-what').get_attribute('data-phase') == 'done'}


def run(a, r):
    o = Options()
    for arg in ('--headless=new', '--no-sandbox', '--disable-gpu', '--window-size=1280,800', '--hide-scrollbars'):
        o.add_argument(arg)
    d = webdriver.Chrome(service=Service('/usr/bin/chromedriver'), options=o)
    try:
        d.get(a.url + '/')
        if a.ready:  # the suite starts the rig's scripted run now: Chromium's start-up is not part of it
            open(a.ready, 'w').close()
        wait('a live master with the link up', lambda: 'link up' in text(d, 'conn'), 90)
        wait('a force frame', lambda: d.find_element(By.ID, 'bar-f1').get_attribute('data-t-ns'))
        # read while the scripted operator squeezes: a page of zeros would prove little
        wait('a force above 0.5 N', lambda: any(abs(float(d.find_element(By.ID, 'bar-' + k).get_attribute('data-value') or 0)) > 0.5
                                                 for k in ('f1', 'f2', 'f3')), 90)
        # At least a.readings, and on until one of them caught a squeeze (the one above may have
        # been its tail, and on a loaded machine the readings can outlast it): a condition, bounded.
        r['readings'] = []
        squeezed = lambda bars: any(abs(float(bars[k]['value'] or 0)) > 0.5 for k in ('f1', 'f2', 'f3'))
        end = time.monotonic() + 90
        while len(r['readings']) < a.readings or (not any(squeezed(x['bars']) for x in r['readings'])
                                                   and time.monotonic() < end and len(r['readings']) < 1000):
            t0 = time.monotonic_ns()
            bars = d.execute_script(READ_BARS)
            t1 = time.monotonic_ns()
            r['readings'].append({'before_ns': t0, 'after_ns': t1, 'bars': bars})
            time.sleep(0.05)  # spacing between readings, not a wait for a result
        r['hand_source'] = text(d, 'hand-source')
        d.save_screenshot(a.shots + '/operator.png')

        d.find_element(By.ID, 'toggle-hand').click()
        r['hand_hidden'] = {'hand_displayed': d.find_element(By.ID, 'hand').is_displayed(),
                            'note_displayed': d.find_element(By.ID, 'hand-hidden').is_displayed()}
        d.find_element(By.ID, 'toggle-hand').click()
        r['hand_shown_again'] = d.find_element(By.ID, 'hand').is_displayed()

        r['mapping_constant'] = click_and_ack(d, 'cmd-mapping-constant')
        wait('the mapping shown as constant', lambda: text(d, 'st-mapping') == 'constant', 30,
             lambda: 'mapping shown: %s; ack: %s; state: %s' % (text(d, 'st-mapping'), r['mapping_constant'],
                                                                 urllib.request.urlopen(a.url + '/api/state').read().decode()[:1500]))
        kp = d.find_element(By.ID, 'kp-value')
        kp.clear()
        kp.send_keys('440')
        r['kp_440'] = click_and_ack(d, 'cmd-kp')
        wait('k_p shown as 440', lambda: text(d, 'st-kp') == '440 deg/m', 30, lambda: 'k_p shown: ' + text(d, 'st-kp'))
        # k_p under the variable mapping: wrong state. Both clicks at once, so that no scripted
        # trial's own mapping command (constant) comes between them on the ring.
        d.find_element(By.ID, 'cmd-mapping-variable').click()
        d.find_element(By.ID, 'cmd-kp').click()
        wait('the acknowledgement of k_p', lambda: d.find_element(By.ID, 'ack').get_attribute('data-status') and
             ' kp ' in text(d, 'ack') and not text(d, 'ack').startswith('sending'), 30, lambda: text(d, 'ack'))
        a_ = d.find_element(By.ID, 'ack')
        r['kp_refused'] = {'text': a_.text, 'status': int(a_.get_attribute('data-status')), 'seq': a_.get_attribute('data-seq')}
        r['shown_state'] = {k: text(d, k) for k in ('st-link', 'st-precontact', 'st-abort', 'st-ks', 'st-kp', 'st-mapping')}
        d.save_screenshot(a.shots + '/operator-commands.png')

        d.get(a.url + '/experimenter')
        # the scripted run may be over by now (the recorder does not need the master)
        wait('the experimenter page', lambda: text(d, 'conn') != 'connecting')
        p = d.find_element(By.ID, 'participant')
        p.clear()
        p.send_keys('browser-test')
        s = d.find_element(By.ID, 'seed')
        s.clear()
        s.send_keys('7')
        Select(d.find_element(By.ID, 'experiment')).select_by_value('exp2')
        Select(d.find_element(By.ID, 'mapping-order')).select_by_value('constant')  # one block: short
        d.find_element(By.ID, 'session-start').click()
        wait('the session open', lambda: text(d, 'session-status').startswith('open'), 30)
        r['session'] = exp2_session(d, a)
        d.find_element(By.ID, 'session-end').click()
        wait('the session ended', lambda: 'session ended' in text(d, 'log'), 30)
        r['browser_log'] = [e['message'] for e in d.get_log('browser')]
    finally:
        d.quit()


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument('--url', required=True)
    ap.add_argument('--shots', required=True)
    ap.add_argument('--out', required=True)
    ap.add_argument('--readings', type=int, default=12)
    ap.add_argument('--ready', help='a file to create once the browser shows the page')
    a = ap.parse_args()
    r = {}
    code = 0
    try:
        run(a, r)
    except Exception as e:  # the suite prints it; any failure of a step is a failed test
        r['error'] = '%s: %s' % (type(e).__name__, e)
        code = 1
    with open(a.out, 'w') as f:
        json.dump(r, f, indent=1)
    print(json.dumps({k: v for k, v in r.items() if k != 'readings'})[:4000])
    return code


if __name__ == '__main__':
    sys.exit(main())
