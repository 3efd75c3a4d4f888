; expect: 6:21 expected a number, found `zero`
(define (problem e1)
  (:domain elevators-sequencedstrips)
  (:objects n0 n1 - count)
  (:init (next n0 n1)
    (= (total-cost) zero))
  (:goal (next n1 n0)))
