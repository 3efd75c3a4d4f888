; Unsolvable: `cold` is exactly "not powered", so no state has both.
(define (problem power-p03)
  (:domain power)
  (:objects wall lamp - node w1 - socket)
  (:init (source wall) (socket-of w1 wall) (free w1) (loose lamp))
  (:goal (and (powered lamp) (cold lamp))))
