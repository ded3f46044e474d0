% The Octave side of `make bench-peers` (scripts/bench_peers.sh): reads the problems that
% `spm_peers export DIR` wrote, solves each (qp, the RC loop as a script, dare, place), times
% each by tic/toc (median of `runs` calls; qp: qp_runs calls, it takes seconds) and writes the
% solutions (*_oct.txt) and oct_times.txt (ms) for `spm_peers compare DIR`.
% Needs GNU Octave >= 6 and octave-control (dare, place).
function peers(dir, qp_runs)
  pkg load control
  rd = @(name) load('-ascii', fullfile(dir, name));
  wr = @(name, x) dlmwrite(fullfile(dir, name), x, 'delimiter', ' ', 'precision', '%.17g');
  t = struct();

  % (1) The condensed CLQR QP: min 1/2 U'HU + g'U, lo <= U <= hi, |U(k) - U(k-1)| <= du, k >= 2.
  H = rd('clqr_H.txt'); g = rd('clqr_g.txt'); b = rd('clqr_bounds.txt');
  N = numel(g);
  Dm = diff(eye(N));
  [t.clqr, U, info] = timed(qp_runs, @() qp_solve(H, g, b, Dm));
  if info.info ~= 0
    fprintf(2, 'peers.m: qp info %d after %d iterations\n', info.info, info.solveiter);
  end
  wr('clqr_u_oct.txt', U);

  % (2) The PID + RC loop of Aridogan, Shan & Leang (2009), Fig. 2(a), sample by sample.
  A = rd('rc_A.txt'); B = rd('rc_B.txt'); C = rd('rc_C.txt'); D = rd('rc_D.txt');
  p = rd('rc_params.txt'); r = rd('rc_r.txt');
  [t.rc, e] = timed(5, @() rc_loop(A, B, C, D, p, r));
  wr('rc_e_oct.txt', e);

  % (3) DARE.
  A = rd('dare_A.txt'); B = rd('dare_B.txt'); Q = rd('dare_Q.txt'); R = rd('dare_R.txt');
  [t.dare, P] = timed(20, @() dare(A, B, Q, R));
  wr('dare_P_oct.txt', P);

  % (4) Pole placement.
  A = rd('place_A.txt'); B = rd('place_B.txt'); pp = rd('place_p.txt');
  poles = pp(:, 1) + 1i * pp(:, 2);
  [t.place, K] = timed(20, @() place(A, B, poles));
  wr('place_K_oct.txt', K);

  f = fopen(fullfile(dir, 'oct_times.txt'), 'w');
  fprintf(f, 'clqr %.17g\nrc %.17g\ndare %.17g\nplace %.17g\n', t.clqr, t.rc, t.dare, t.place);
  fclose(f);
end

% Octave's qp on the condensed QP from U = 0 (feasible): the solution and qp's info struct.
function [U, info] = qp_solve(H, g, b, Dm)
  N = numel(g);
  [U, ~, info] = qp(zeros(N, 1), H, g, [], [], b(1) * ones(N, 1), b(2) * ones(N, 1), ...
                    -b(3) * ones(N - 1, 1), Dm, b(3) * ones(N - 1, 1));
end

% Median wall time (ms) of `runs` calls of fn, and the outputs of the last call.
function [ms, varargout] = timed(runs, fn)
  times = zeros(runs, 1);
  for i = 1:runs
    t0 = tic;
    [varargout{1:max(nargout - 1, 1)}] = fn();
    times(i) = 1e3 * toc(t0);
  end
  ms = median(times);
end

% The loop of spm::design::RcLoop: y = C x + D u, e = r - y, c = k_rc s[k - D + m2] (D = N - m1),
% u = PID(e + c), s[k+1] = -b s[k] + a (s[k - D] + e), x = A x + B u; the plant feedthrough's
% algebraic loop solved exactly. The delay line of s is a circular buffer of D + 1 values.
function e = rc_loop(A, B, C, D, p, r)
  kp = p(1); ki = p(2); kd = p(3); ts = p(4); krc = p(5); m1 = p(6); m2 = p(7);
  qa = p(8); qb = p(9); N = p(10);
  Dd = N - m1; L = Dd + 1;
  buf = zeros(L, 1); head = 1;   % buf(head) = s[k]; s[k - j] in buf(mod(head - 1 - j, L) + 1)
  x = zeros(size(A, 1), 1); I = 0; vprev = 0;
  dc = kp + ki * ts + kd / ts; cd = kd / ts;
  e = zeros(numel(r), 1);
  for k = 1:numel(r)
    c = krc * buf(mod(head - 1 - (Dd - m2), L) + 1);
    a = buf(mod(head - 1 - Dd, L) + 1);
    f = ki * I - cd * vprev;
    y = (C * x + D * (dc * (r(k) + c) + f)) / (1 + D * dc);
    ek = r(k) - y;
    s_next = -qb * buf(head) + qa * (a + ek);
    v = ek + c;
    u = dc * v + f;
    I = I + ts * v; vprev = v;
    x = A * x + B * u;
    head = mod(head, L) + 1; buf(head) = s_next;
    e(k) = ek;
  end
end
