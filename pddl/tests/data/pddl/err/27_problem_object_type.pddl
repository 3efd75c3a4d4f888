; expect: 7:14 argument `p0` of `lift-at` has type `passenger`, but parameter `?lift` needs `elevator`
(define (problem e1)
  (:domain elevators-sequencedstrips)
  (:objects n0 n1 - count p0 - passenger fast0 - fast-elevator)
  (:init
    (next n0 n1)
    (lift-at p0 n0)
    (= (total-cost) 0))
  (:goal (passenger-at p0 n1))
  (:metric minimize (total-cost)))
